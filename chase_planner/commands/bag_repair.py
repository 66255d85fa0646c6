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
``chase bag-repair BAG``: make the bag of a killed recorder, or a damaged bag, readable again.

A bag that reads and passes its checks (CRCs, structure, ``metadata.yaml``) is left unchanged;
otherwise every good chunk is kept and the line says what was dropped.
"""

import argparse

from chase_planner.io.bag import repair_bag

HELP = ('rewrite the bag of a killed recorder, or a damaged bag, into a valid bag (good chunks '
        'are kept)')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the subcommand's arguments.

    :param parser: the subcommand's parser
    """
    parser.add_argument('bag', help='the bag directory (or its .mcap file)')
    parser.add_argument('-o', '--output', default=None,
                        help='write the repaired bag to this new directory instead of in place '
                        '(in place, the damaged file is kept as <name>.mcap.damaged)')


def run(args: argparse.Namespace) -> int:
    """
    Repair the bag and print one line saying what was recovered.

    :param args: the parsed arguments
    :return: 0
    """
    report = repair_bag(args.bag, args.output)
    if report.was_valid:
        print(f'{report.path}: already a valid bag ({report.messages} messages, '
              f'{report.topics} topics); left unchanged')
        return 0
    line = (f'{report.path}: repaired, {report.messages} messages on {report.topics} topics '
            f'recovered, {report.dropped_bytes} unusable bytes dropped')
    if report.dropped_chunks:
        line += f', {report.dropped_chunks} of {report.chunks} chunks damaged and dropped'
    if report.dropped_messages:
        line += f', {report.dropped_messages} message(s) of unusable topics dropped'
    if report.backup is not None:
        line += f'; damaged file kept as {report.backup}'
    print(line)
    return 0
