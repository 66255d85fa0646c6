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
The documents' commands are tests: every shell block of README.md and docs/guide.md is run.

A small collector of our own (no new dependency; pytest-codeblocks and pytest-markdown-docs
would run each block in a fresh shell, a Python start and the imports per command, several
seconds each on a shared 2-core machine): it reads every fenced block marked ``sh``, ``bash``,
``console`` or ``shell`` and runs it, line by line, in a scratch directory that holds the
repository's ``config``, ``docs`` and ``tools`` and the committed sample bags under ``bags``
(so a command writes nothing into the repository):

- ``chase ...`` runs in this process through :func:`chase_planner.cli.main`, the function of
  the console script; ``make demo|bench|reliability VAR=...`` runs the ``chase`` command that
  the Makefile's recipe runs (test_make_targets_are_the_chase_commands checks the recipes);
  ``. .venv/bin/activate`` is left out: the tests run in the environment they were started in
  (test/test_venv_activate.py tests the activation).
- A node executable (``planner``, ``target_emulator``, ``obstacle_map``, ``recorder``,
  ``fleet``; by name, by ``.venv/bin/`` path or as ``ros2 run chase_planner NAME``) is started
  with the line's arguments, in this process (a fresh Context initialized with them, the node
  constructed, then destroyed), never spun: the arguments, params files, maps and parameter
  values are what the check is about. Blocks with such lines are ``START`` entries below.
- Any other line fails: a block the collector cannot run must be listed in ``SPECIAL``.

``SPECIAL`` is the one place that says which block is not run as written: keyed by the file and
the block's first command line, it gives the kind (``START``, ``SMALLER``: run with the
replacements given, ``ARGS``: only the arguments are parsed, by the real parser, because the
command takes minutes and the suite runs its small size elsewhere, ``NOT_RUN``: with the
reason) and the words that the visible note in the paragraph above the block must contain, so
a reader sees what the tests do. An unlisted block that cannot run fails, and so does an entry
whose block is gone.

A ``text`` block that directly follows a shell block (nothing but blank lines between) is what
it prints, and is compared with what the run printed on stdout (for ``START`` blocks: the
nodes' log lines, as they start), normalised: runs of white space are one space, a number with
a decimal part or an exponent matches any such number (integers, such as tick counts, must be
equal, unless the block's entry says ``any_number``: a run whose timing changes them), ``...``
in a line matches any text and a line ``...`` any number of lines.
"""

import contextlib
from dataclasses import dataclass, field
import io
from pathlib import Path
import re
import shlex
from typing import Dict, List, Optional, Sequence, Tuple

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = ('README.md', 'docs/guide.md')
SHELLS = {'sh', 'bash', 'console', 'shell'}
NODES = ('planner', 'target_emulator', 'obstacle_map', 'recorder', 'fleet')
#: make target -> (the chase subcommand its recipe runs, the variable of its arguments)
MAKE_TARGETS = {'demo': ('demo', 'DEMO_ARGS'), 'bench': ('bench', 'BENCH_ARGS'),
                'reliability': ('reliability', 'RELIABILITY_ARGS')}

RUN = 'run'
START = 'start'
SMALLER = 'smaller'
ARGS = 'args'
NOT_RUN = 'not run'


@dataclass(frozen=True)
class Special:
    """How the tests treat a block that is not simply run."""

    kind: str
    #: words the visible note above the block must contain
    note: Tuple[str, ...]
    #: SMALLER: (what the doc says, what the test runs instead)
    replace: Tuple[Tuple[str, str], ...] = ()
    #: a regular expression of the lines of the output that are not compared, on either side
    ignore: Optional[str] = None
    #: every number of the output matches any number, integers too (a run that depends on timing)
    any_number: bool = False


GUIDE = 'docs/guide.md'
_SOURCED = 'Not run by the tests: it needs a sourced ROS 2'
_START = 'The tests start'
_ARGS = 'The tests parse these arguments'

#: (file, first command line of the block) -> how the block is treated; the one place of the
#: mapping between what the documents show and what the tests run
SPECIAL: Dict[Tuple[str, str], Special] = {
    # the progress lines (every 0.5 s) before the verdict depend on the machine's timing
    ('README.md', 'make demo'): Special(
        SMALLER, ("DEMO_ARGS='--speed-up 4'", 'numbers normalised', 'progress lines'),
        (('make demo', "make demo DEMO_ARGS='--speed-up 4'"),),
        ignore=r'tick +\d+ +distance .* (IDLE|WAITING_FOR_MAP|CHASING|AVOIDING|TARGET_LOST)$',
        any_number=True),
    ('README.md', 'make test'): Special(NOT_RUN, ('Not run by the tests', 'the test suite')),
    ('README.md', 'ros2 run chase_planner planner --ros-args -p method:=iterative_recovery '
                  '-p map_file:=config/maps/pendulum.geojson'): Special(START, (_START,)),
    (GUIDE, 'tools/lock_requirements.py python3.10 python3.11 python3.12 python3.13'): Special(
        NOT_RUN, ('Not run by the tests', 'package index')),
    (GUIDE, 'source /opt/ros/jazzy/setup.bash'): Special(NOT_RUN, (_SOURCED,)),
    (GUIDE, 'share=$(ros2 pkg prefix chase_planner)/share/chase_planner'): Special(
        NOT_RUN, (_SOURCED,)),
    (GUIDE, '. .venv/bin/activate\nobstacle_map'): Special(START, (_START,)),
    (GUIDE, 'planner --ros-args -r __ns:=/robot1'): Special(START, (_START,)),
    (GUIDE, 'planner --ros-args -p intercept:=lead'): Special(START, (_START,)),
    (GUIDE, 'target_emulator --ros-args -p map_file:=config/maps/boston_harbor.geojson'):
        Special(START, (_START,)),
    (GUIDE, "make demo DEMO_ARGS='--map boston_harbor --speed-up 5'"): Special(ARGS, (_ARGS,)),
    (GUIDE, 'obstacle_map --ros-args -p map_file:=config/maps/house.yaml'): Special(
        START, (_START,)),
    (GUIDE, 'planner --ros-args -p map_file:=config/maps/pendulum.geojson -p kinematics'):
        Special(START, (_START,)),
    (GUIDE, 'planner --ros-args -p scan_obstacles:=true'): Special(START, (_START,)),
    (GUIDE, 'fleet --ros-args -p chasers:=4'): Special(START, (_START,)),
    (GUIDE, 'chase sim --map config/maps/pendulum.geojson --live'): Special(ARGS, (_ARGS,)),
    (GUIDE, 'target_emulator --ros-args -p motion:=track'): Special(START, (_START,)),
    (GUIDE, 'make bench BENCH_ARGS=--quick'): Special(ARGS, (_ARGS, '--tiny')),
    (GUIDE, 'make reliability RELIABILITY_ARGS=--quick'): Special(ARGS, (_ARGS, 'small size')),
}


@dataclass
class Block:
    """One fenced shell block of a document."""

    path: str
    line: int
    lines: List[str]
    #: the paragraph right above the block
    note: str
    #: the text block right after it, if any
    output: Optional[str] = None
    commands: List[str] = field(default_factory=list)

    @property
    def text(self) -> str:
        """Return the block's lines, stripped, without prompts and empty lines."""
        return '\n'.join(s.strip()[2:] if s.strip().startswith('$ ') else s.strip()
                         for s in self.lines if s.strip())

    def keys(self) -> List[Tuple[str, str]]:
        """Return the ``SPECIAL`` keys of this block: the text must start with the key."""
        return [k for k in SPECIAL if k[0] == self.path and self.text.startswith(k[1])]

    @property
    def special(self) -> Optional[Special]:
        keys = self.keys()
        return SPECIAL[keys[0]] if len(keys) == 1 else None

    def __str__(self) -> str:
        return f'{self.path}:{self.line}'


_FENCE = re.compile(r'^(`{3,}|~{3,})\s*([\w+-]*)')


def commands_of(lines: Sequence[str]) -> List[str]:
    """
    Return the commands of a shell block: continuations joined, comments and prompts removed.

    :param lines: the block's lines
    """
    out: List[str] = []
    pending = ''
    for raw in lines:
        line = raw.rstrip()
        if line.startswith('$ '):
            line = line[2:]
        if line.endswith('\\'):
            pending += line[:-1] + ' '
            continue
        line = pending + line
        pending = ''
        words = shlex.split(line, comments=True)
        if words:
            out.append(shlex.join(words))
    return out


def parse_blocks(path: str, text: str) -> List[Block]:
    """
    Return the shell blocks of a Markdown text, with the note above and the output after each.

    :param path: the file, for messages
    :param text: its content
    """
    lines = text.splitlines()
    blocks: List[Block] = []
    fences = []                          # (start, end, info) of every fenced block
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, info = m.group(1), m.group(2).lower()
        j = i + 1
        while j < len(lines) and not lines[j].startswith(fence):
            j += 1
        fences.append((i, j, info))
        i = j + 1
    for n, (start, end, info) in enumerate(fences):
        if info not in SHELLS:
            continue
        body = lines[start + 1:end]
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        para: List[str] = []
        while k >= 0 and lines[k].strip() and not lines[k].startswith('```'):
            para.insert(0, lines[k])
            k -= 1
        output = None
        if n + 1 < len(fences) and fences[n + 1][2] == 'text':
            nstart, nend, _ = fences[n + 1]
            if all(not s.strip() for s in lines[end + 1:nstart]):
                output = '\n'.join(lines[nstart + 1:nend])
        block = Block(path, start + 1, body, ' '.join(para), output)
        block.commands = commands_of(body)
        blocks.append(block)
    return blocks


def all_blocks() -> List[Block]:
    """Return the shell blocks of every document in ``DOCS``."""
    out: List[Block] = []
    for rel in DOCS:
        out += parse_blocks(rel, (REPO / rel).read_text(encoding='utf-8'))
    return out


#: a number with a decimal part or an exponent: it matches any such number
_DECIMAL = re.compile(r'[-+]?\d+(?:\.\d+(?:[eE][-+]?\d+)?|[eE][-+]?\d+)')
#: any number, integers too (``Special.any_number``)
_NUMBER = re.compile(r'[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?')


def _normal(line: str, any_number: bool = False) -> str:
    return ' '.join((_NUMBER if any_number else _DECIMAL).sub('#', line).split())


def output_matches(shown: str, printed: str, ignore: Optional[str] = None,
                   any_number: bool = False) -> bool:
    """
    Tell whether what a command printed is what the document shows, normalised.

    :param shown: the document's text block (``...`` lines match any lines)
    :param printed: what the command printed
    :param ignore: a regular expression of lines left out on both sides
    :param any_number: integers match any number too (else only decimals do)
    """
    def kept(text: str) -> List[str]:
        return [_normal(s, any_number) for s in text.strip().splitlines()
                if not (ignore and re.match(ignore, s))]

    want = kept(shown)
    got = kept(printed)
    # ``...`` inside a line stands for any text
    patterns = [re.compile('.*'.join(map(re.escape, w.split('...'))) + '$') for w in want]

    def match(i: int, j: int) -> bool:
        if i == len(want):
            return j == len(got)
        if want[i] == '...':
            return any(match(i + 1, k) for k in range(j, len(got) + 1))
        return j < len(got) and bool(patterns[i].match(got[j])) and match(i + 1, j + 1)

    return match(0, 0)


# --- running a block ------------------------------------------------------------------------

@pytest.fixture
def scratch(tmp_path, monkeypatch) -> Path:
    """Make a directory that looks like a checkout to the commands, and make it the cwd."""
    for name in ('config', 'docs', 'tools'):
        (tmp_path / name).symlink_to(REPO / name)
    (tmp_path / 'bags').mkdir()
    for p in sorted((REPO / 'bags').iterdir()):
        # the committed sample bags and their pictures, none of a user's runs
        if re.fullmatch(r'(pendulum|enclosure)-(shortest_leap|iterative_recovery)(\.png)?',
                        p.name):
            (tmp_path / 'bags' / p.name).symlink_to(p)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _run_chase(argv: List[str], only_parse: bool) -> Tuple[int, str]:
    from chase_planner import cli
    out = io.StringIO()
    if only_parse:
        from chase_planner.errors import UsageError
        try:
            cli.build_parser().parse_args(argv)
        except UsageError as exc:
            return 2, str(exc)
        return 0, ''
    with contextlib.redirect_stdout(out):
        code = cli.main(argv)
    return code, out.getvalue()


def _start_node(name: str, args: List[str]) -> None:
    """Start the node ``name`` with its command line ``args``, in a fresh Context; destroy it."""
    import importlib

    import rclpy
    from rclpy.context import Context

    classes = {'planner': ('planner_node', 'PlannerNode'),
               'target_emulator': ('target_emulator_node', 'TargetEmulatorNode'),
               'obstacle_map': ('obstacle_map_node', 'ObstacleMapNode'),
               'recorder': ('recorder_node', 'RecorderNode'),
               'fleet': ('fleet_node', 'FleetNode')}
    module, cls = classes[name]
    node_class = getattr(importlib.import_module(f'chase_planner.ros.{module}'), cls)
    given = [args[i + 1].split(':=', 1)[0] for i, w in enumerate(args[:-1])
             if w in ('-p', '--param')]
    context = Context()
    rclpy.init(args=[name] + args, context=context)
    try:
        node = node_class(context=context)
        try:
            # a misspelled parameter is only warned about by the node: here it fails
            unknown = [p for p in given if not node.has_parameter(p)]
            assert not unknown, f'{name} has no parameter {unknown}'
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def _node_of(words: List[str]) -> Optional[Tuple[str, List[str]]]:
    if words[:3] == ['ros2', 'run', 'chase_planner'] and len(words) > 3:
        words = words[3:]
    exe = words[0].rsplit('/', 1)[-1] if words[0] in NODES or words[0].startswith(
        '.venv/bin/') else None
    if exe in NODES:
        return exe, [w for w in words[1:] if w != '&']
    return None


def _make_to_chase(words: List[str]) -> List[str]:
    """Return the ``chase`` arguments that ``make TARGET VAR=...`` runs."""
    target = words[1]
    assert target in MAKE_TARGETS, f'make {target}: the collector runs only {list(MAKE_TARGETS)}'
    sub, var = MAKE_TARGETS[target]
    argv = [sub]
    for w in words[2:]:
        name, _, value = w.partition('=')
        assert name == var, f'make {target}: unknown variable {name}'
        argv += shlex.split(value)
    return argv


def run_block(block: Block, special: Optional[Special]) -> str:
    """
    Run one block as ``special`` says; return what it printed. Fails on a command that fails.

    :param block: the block
    :param special: its ``SPECIAL`` entry, None to run it as written
    """
    kind = special.kind if special else RUN
    printed = []
    for command in block.commands:
        if special is not None:
            for old, new in special.replace:
                command = command.replace(old, new)
        words = shlex.split(command)
        node = _node_of(words)
        if node is not None:
            assert kind == START, f'{block}: a node line needs a START entry in SPECIAL'
            _start_node(*node)
            continue
        if words[0] == '.' and words[1:] == ['.venv/bin/activate']:
            continue        # the tests run in the environment they were started in
        if words[0] == 'make':
            argv = _make_to_chase(words)
        elif words[0] in ('chase', '.venv/bin/chase'):
            argv = words[1:]
        else:
            raise AssertionError(f'{block}: the collector cannot run {command!r}: list the '
                                 'block in SPECIAL of test/test_docs.py')
        code, out = _run_chase(argv, only_parse=kind == ARGS)
        assert code == 0, f'{block}: {command!r} exited {code}: {out[-2000:]}'
        printed.append(out)
    return ''.join(printed)


# --- the tests ---------------------------------------------------------------------------------

BLOCKS = all_blocks()


def test_the_documents_have_shell_blocks_and_every_special_entry_has_its_block():
    assert len(BLOCKS) >= 10 and all(b.commands for b in BLOCKS), [str(b) for b in BLOCKS]
    for block in BLOCKS:
        assert len(block.keys()) <= 1, f'{block} matches {block.keys()}'
    for key in SPECIAL:
        found = [str(b) for b in BLOCKS if key in b.keys()]
        assert len(found) == 1, f'SPECIAL entry {key} matches the blocks {found}'


@pytest.mark.parametrize('block', [b for b in BLOCKS if b.special], ids=str)
def test_a_block_not_run_as_written_says_so_above_it(block):
    note = ' '.join(block.note.split())
    assert note.startswith('*') and note.endswith('*'), f'{block}: no note line above it'
    for words in block.special.note:
        assert words in note, f'{block}: the note above the block lacks {words!r}: {note!r}'


@pytest.mark.parametrize('block', [b for b in BLOCKS if not b.special], ids=str)
def test_a_block_run_as_written_has_no_note(block):
    """A note above a block that the tests run as written would be a false one."""
    note = ' '.join(block.note.split())
    assert not (note.startswith('*') and 'the tests' in note.lower()), (
        f'{block}: a note, but no SPECIAL entry: {note!r}')


@pytest.mark.parametrize('block', [b for b in BLOCKS if not b.special or
                                   b.special.kind != NOT_RUN], ids=str)
def test_the_block_runs_and_prints_what_the_document_shows(block, scratch, capfd):
    printed = run_block(block, block.special)
    if block.special and block.special.kind == START:
        captured = capfd.readouterr()       # the nodes' log lines, written by rcutils
        printed = captured.out + captured.err
    if block.output is not None:
        special = block.special or Special(RUN, ())
        assert output_matches(block.output, printed, special.ignore, special.any_number), (
            f'{block}: it printed\n{printed}\nthe document shows\n{block.output}')


def test_make_targets_are_the_chase_commands():
    """The collector runs ``make demo`` as ``chase demo $(DEMO_ARGS)``: so does the Makefile."""
    makefile = (REPO / 'Makefile').read_text(encoding='utf-8')
    for target, (sub, var) in MAKE_TARGETS.items():
        recipe = re.search(rf'(?m)^{target}: \$\(stamp\)\n((?:\t.*\n)+)', makefile)
        assert recipe, target
        assert f"'$(venv_dir)/bin/chase' {sub} $({var})" in recipe.group(1), target


# --- the collector itself ------------------------------------------------------------------

def test_collector_reads_commands_notes_and_outputs():
    text = '\n'.join(['Intro.', '', '*Not run: because.*', '', '```sh',
                      'chase sim --map m \\', '    --seed 3   # a comment', '$ chase plot x',
                      '```', '', '```text', '{"ticks": 30}', '```', '', '```python',
                      'print(1)', '```'])
    [block] = parse_blocks('x.md', text)
    assert block.commands == ['chase sim --map m --seed 3', 'chase plot x']
    assert block.note == '*Not run: because.*' and block.output == '{"ticks": 30}'
    assert block.line == 5


@pytest.mark.parametrize('shown, printed, same', [
    ('tick   3  distance 6.00 m', 'tick   3 distance 0.09 m', True),
    ('tick   3  distance 6.00 m', 'tick 41 distance 0.09 m', False),
    ('{"ticks": 30, "gap": 0.2037624354964014}', '{"ticks": 30, "gap": 0.2037624354964}', True),
    ('{"ticks": 30, "gap": 2.9999999999999996}', '{"ticks": 30, "gap": 3.0}', True),
    ('{"ticks": 30}', '{"ticks": 31}', False),
    ('a\n...\nz', 'a\nb\nc\nz', True),
    ('a\n...\nz', 'a\nz', True),
    ('a\nz', 'a\nb\nz', False),
    ('{"ticks": 57, "reproduced": true, ...}', '{"ticks": 57, "reproduced": true, "x": 1}', True),
    ('{"ticks": 57, "reproduced": true, ...}', '{"ticks": 57, "reproduced": false}', False),
    ('CAPTURED after 3 ticks', 'UNREACHABLE after 3 ticks', False),
    ('{"outcome": "captured", "ticks": 30}', '{"outcome": "timeout", "ticks": 30}', False),
])
def test_output_normalisation(shown, printed, same):
    assert output_matches(shown, printed) is same


def test_ignored_lines_are_left_out_on_both_sides():
    demo = SPECIAL[('README.md', 'make demo')]
    ignore = demo.ignore
    assert demo.any_number
    shown = 'demo: x\ntick 3 distance 6.00 m WAITING_FOR_MAP\ntick 41 distance 0.09 m CAPTURED'
    assert output_matches(shown, 'demo: x\ntick 55 distance 0.10 m CAPTURED', ignore, True)
    assert output_matches(shown, 'demo: x\ntick 2 distance 6.00 m IDLE\ntick 8 distance 4.00 m '
                          'CHASING\ntick 55 distance 0.10 m CAPTURED', ignore, True)
    assert not output_matches(shown, 'demo: x\ntick 55 distance 0.10 m UNREACHABLE', ignore,
                              True)
    assert not output_matches(shown, 'demo: x\ntick 55 distance 0.10 m CAPTURED', ignore)


def test_an_unlisted_block_that_cannot_run_fails(scratch):
    [block] = parse_blocks('x.md', '```sh\nsource /opt/ros/jazzy/setup.bash\n```\n')
    with pytest.raises(AssertionError, match='list the block in SPECIAL'):
        run_block(block, None)
    [block] = parse_blocks('x.md', '```sh\nplanner --ros-args -p method:=bug0\n```\n')
    with pytest.raises(AssertionError, match='START entry'):
        run_block(block, None)


def test_a_failing_command_fails_its_block(scratch):
    [block] = parse_blocks('x.md', '```sh\nchase sim --map config/maps/no-such.geojson\n```\n')
    with pytest.raises(AssertionError, match='exited 2'):
        run_block(block, None)
    from chase_planner.errors import UsageError
    [block] = parse_blocks('x.md', '```sh\nplanner --ros-args -p chaser_speed:=-1.0\n```\n')
    with pytest.raises(UsageError, match='chaser_speed'):
        run_block(block, Special(START, ()))
    [block] = parse_blocks('x.md', '```sh\nfleet --ros-args -p chaser:=4\n```\n')
    with pytest.raises(AssertionError, match=r"fleet has no parameter \['chaser'\]"):
        run_block(block, Special(START, ()))
