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

"""Packaging for chase_planner (ament_python)."""

import os

from setuptools import find_packages
from setuptools import setup

package_name = 'chase_planner'
share = os.path.join('share', package_name)


def config_files():
    """
    Return data_files entries for everything under config/, keeping the tree.

    :returns: list of ``(install_dir, [files])``, one entry per directory holding files
    """
    entries = []
    for dirpath, _, filenames in sorted(os.walk('config')):
        files = sorted(os.path.join(dirpath, name) for name in filenames)
        if files:
            entries.append((os.path.join(share, dirpath), files))
    return entries


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        (share, ['package.xml']),
    ] + config_files(),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='chase_planner developers',
    maintainer_email='chase-planner@example.com',
    description='Pursue a moving target point through polygon obstacles (Boral & Biswas 2017).',
    license='Apache-2.0',
    # colcon test runs pytest for packages that declare it as a test dependency
    extras_require={'test': ['pytest']},
    # the nodes' entry points take charge of SIGINT and SIGTERM before importing the node
    # module (chase_planner/ros/entry.py, docs/design.md section 16)
    entry_points={
        'console_scripts': [
            'planner = chase_planner.ros.entry:planner',
            'target_emulator = chase_planner.ros.entry:target_emulator',
            'obstacle_map = chase_planner.ros.entry:obstacle_map',
            'recorder = chase_planner.ros.entry:recorder',
            'fleet = chase_planner.ros.entry:fleet',
            'chase = chase_planner.cli:main',
        ],
    },
)
