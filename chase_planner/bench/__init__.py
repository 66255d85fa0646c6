# Copyright 2026 chase_planner developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The benchmarks behind ``chase bench``: numbers for a report, never timed asserts.

:mod:`~chase_planner.bench.core` (time per tick against obstacle count) and
:mod:`~chase_planner.bench.methods` (every method on the same worlds) are pure core, no rclpy;
:mod:`~chase_planner.bench.nodes` and :mod:`~chase_planner.bench.recorder` run the nodes (rclpy,
imported when they run). :mod:`~chase_planner.bench.worlds` generates every benchmark world.
"""
