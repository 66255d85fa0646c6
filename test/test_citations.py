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
Every citation of a design document points into docs/design.md, at something that exists.

The one citation form (docs/design.md section 10): ``docs/design.md section 5.2`` (or
``docs/design.md sec. 5.2``, ``docs/design.md sections 5.2 and 5.3``) and
``docs/design.md rule 4b`` (or ``docs/design.md rules 1-7``,
``docs/design.md rules 1, 2, 4b and 7``); in Markdown the file name may be a link. Every
tracked text file is scanned: a cited section or rule that docs/design.md lacks fails, and so
does any other way of citing a design document or an issue, and any path into a folder outside
the repository.
Inside docs/design.md itself the prefix is left out, and its bare references must exist too.

The patterns below are assembled from pieces, so that this file passes its own scan.
"""

from dataclasses import dataclass
import pathlib
import re
import subprocess
from typing import Dict, FrozenSet, Iterable, List, Optional, Sequence, Tuple

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
DESIGN = 'docs/design.md'
#: directories a walk of the tree skips when git is not available (and user recordings)
SKIP_DIRS = {'.git', '.venv', 'build', 'install', 'log', 'tmp', 'bags', '__pycache__',
             '.pytest_cache', '.hypothesis'}
#: files known to be binary
BINARY_SUFFIXES = {'.png', '.mcap', '.jpg', '.jpeg', '.gif', '.pdf', '.db3', '.zip', '.gz'}

#: non-canonical citations that another change removes; each entry must still be there
#: (test_pending_exemptions_are_still_needed), so that it is deleted here as soon as it is fixed
D = 'design'
R = 'ru' 'le'
PENDING: Dict[str, Tuple[str, ...]] = {}

_DOC = r'(?:\[docs/design\.md\]\([^)\s]*\)|docs/design\.md)'
_RULE_ID = r'\d+[a-z]?'
_SEC_ID = r'\d+(?:\.\d+)*'
_SEP = r'(?:\s*,\s*(?:and\s+)?|\s+and\s+|\s*-\s*|\s*\u2013\s*|\s+to\s+)'


def _id_list(one: str) -> str:
    return rf'{one}(?:{_SEP}{one})*'


_RULE_WORD = 'ru' 'les?'
_SECTION_WORD = r'(?:sections?|sec\.)'
CANON_SECTION = re.compile(rf'{_DOC}\s+{_SECTION_WORD}\s+(?P<ids>{_id_list(_SEC_ID)})(?!\w)',
                           re.I)
CANON_RULE = re.compile(rf'{_DOC}\s+{_RULE_WORD}\s+(?P<ids>{_id_list(_RULE_ID)})(?!\w)', re.I)
#: inside docs/design.md the same without the file name, also with ranges written "N to M"
BARE_SECTION = re.compile(rf'\b{_SECTION_WORD}\s+(?P<ids>{_id_list(_SEC_ID)})(?!\w)', re.I)
BARE_RULE = re.compile(rf'\b{_RULE_WORD}\s+(?P<ids>{_id_list(_RULE_ID)})(?!\w)', re.I)

#: (pattern, why) of every other way of citing; checked after the canonical ones are blanked
NON_CANONICAL: Tuple[Tuple['re.Pattern[str]', str], ...] = (
    (re.compile(rf'(?<!docs/)(?<!\]\()\b{D}\.md\b', re.I),
     f'names {D}.md without its place in the repository (write docs/{D}.md)'),
    (re.compile(rf'\b{D}(?:\'s)?\s+(?:doc(?:ument)?\s+)?'
                r'(?:sections?|sec\.|\u00a7|table|topics?|rules?|parameters?)', re.I),
     f'cites "the {D}" instead of docs/{D}.md'),
    (re.compile(rf'\b(?:of|in)\s+the\s+{D}\b(?!\.md)', re.I),
     f'cites "the {D}" instead of docs/{D}.md'),
    (re.compile(rf'\b{_RULE_WORD}\s+\d+[a-z]?\b', re.I),
     f'a rule number without docs/{D}.md before it'),
    (re.compile(r'\bissues?\s*#?\s*\d+', re.I),
     'cites an issue number: say what is meant, an issue is not part of the repository'),
    (re.compile('shar' 'ed/'), 'points into a folder outside the repository'),
    (re.compile('see' 'ds/'), 'points into a folder outside the repository'),
)
#: in docs/, a link relative to that folder is fine
RELATIVE_LINK = re.compile(rf'\]\({D}\.md', re.I)


@dataclass(frozen=True)
class Targets:
    """What docs/design.md offers to cite: section numbers, rule and sub-rule names."""

    sections: FrozenSet[str]
    rules: FrozenSet[str]


@dataclass(frozen=True)
class Problem:
    """One bad citation: where, what it says and why it is bad."""

    path: str
    line: int
    text: str
    why: str

    def __str__(self) -> str:
        return f'{self.path}:{self.line}: {self.text!r}: {self.why}'


def design_targets(text: str) -> Targets:
    """
    Parse the headings and rule names of a design document.

    Sections are headings ``## N. Title``, ``### N.M Title``; rules are level-4 headings
    ``Rule N. Title``; sub-rules are list items that start with a bold ``Nx.``.

    :param text: the document
    """
    sections = re.findall(r'(?m)^#{2,4} (\d+(?:\.\d+)*)\.? ', text)
    rules = re.findall(r'(?m)^#{3,5} Rule (\d+)\. ', text)
    subrules = re.findall(r'(?m)^\s*- \*\*(\d+[a-z])\.\*\*', text)
    return Targets(frozenset(sections), frozenset(rules) | frozenset(subrules))


def _without_comment_markers(text: str) -> str:
    """Blank the comment markers that start lines, so a citation may wrap across lines."""
    return re.sub(r'(?m)^[ \t]*(?:#+|//+|\*+|;+)', lambda m: ' ' * len(m.group(0)), text)


def _blank(text: str, start: int, end: int) -> str:
    return text[:start] + ' ' * (end - start) + text[end:]


def _expand(ids: str, kind: str) -> Tuple[List[str], Optional[str]]:
    """
    Return the single ids of an id list such as ``1, 2, 4b and 7`` or ``1-7``.

    :returns: the ids and, for a malformed range, the reason
    """
    out: List[str] = []
    items = re.split(r'\s*,\s*(?:and\s+)?|\s+and\s+', ids.strip())
    for item in items:
        ends = re.split(r'\s*[-\u2013]\s*|\s+to\s+', item)
        if len(ends) == 1:
            out.append(ends[0])
            continue
        lo, hi = ends[0], ends[-1]
        if kind == 'section' or (lo.isdigit() and hi.isdigit()):
            if not (lo.isdigit() and hi.isdigit() and int(lo) <= int(hi)):
                return out, f'malformed range {item!r}'
            out.extend(str(n) for n in range(int(lo), int(hi) + 1))
        elif lo[:-1] == hi[:-1] and lo[-1].isalpha() and hi[-1].isalpha() and lo <= hi:
            out.extend(lo[:-1] + chr(c) for c in range(ord(lo[-1]), ord(hi[-1]) + 1))
        else:
            return out, f'malformed range {item!r}'
    return out, None


def _check_ids(ids: str, kind: str, targets: Targets) -> Optional[str]:
    found, bad = _expand(ids, kind)
    if bad:
        return bad
    have = targets.sections if kind == 'section' else targets.rules
    missing = [i for i in found if i not in have]
    if missing:
        return f'docs/{D}.md has no {kind} {", ".join(missing)}'
    return None


def check_text(path: str, text: str, targets: Targets,
               pending: Sequence[str] = ()) -> List[Problem]:
    """
    Return the bad citations of one file's text.

    :param path: the file, relative to the repository root (``docs/design.md`` is checked for
        its bare references instead of the prefixed form)
    :param text: its content
    :param targets: what docs/design.md offers
    :param pending: exact strings to leave alone (see ``PENDING``)
    """
    for s in pending:
        text = text.replace(s, ' ' * len(s))
    scan = _without_comment_markers(text)
    problems: List[Problem] = []

    def line_of(pos: int) -> int:
        return text.count('\n', 0, pos) + 1

    def shown(m: 're.Match[str]') -> str:
        return ' '.join(m.group(0).split())

    canonical = ((CANON_SECTION, 'section'), (CANON_RULE, 'rule'))
    if path == DESIGN:
        canonical += ((BARE_SECTION, 'section'), (BARE_RULE, 'rule'))
    for pattern, kind in canonical:
        for m in list(pattern.finditer(scan)):
            why = _check_ids(m.group('ids'), kind, targets)
            if why:
                problems.append(Problem(path, line_of(m.start()), shown(m), why))
            scan = _blank(scan, m.start(), m.end())
    if path.startswith('docs/'):
        for m in list(RELATIVE_LINK.finditer(scan)):
            scan = _blank(scan, m.start(), m.end())
    for pattern, why in NON_CANONICAL:
        for m in pattern.finditer(scan):
            problems.append(Problem(path, line_of(m.start()), shown(m), why))
    return sorted(problems, key=lambda p: (p.line, p.text))


def count_citations(text: str) -> int:
    """Return the number of canonical citations in a text."""
    scan = _without_comment_markers(text)
    return len(CANON_SECTION.findall(scan)) + len(CANON_RULE.findall(scan))


def repository_files(root: pathlib.Path = ROOT) -> List[str]:
    """
    Return the tracked files (``git ls-files``), else a walk of the tree, relative to ``root``.

    The walk skips virtual environments, colcon output and user recordings (``SKIP_DIRS``).
    """
    try:
        done = subprocess.run(['git', 'ls-files', '-z'], cwd=str(root), capture_output=True,
                              timeout=60, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        done = None
    if done is not None and done.returncode == 0 and done.stdout:
        return sorted(p for p in done.stdout.decode('utf-8').split('\0') if p)
    out = []
    for p in root.rglob('*'):
        rel = p.relative_to(root)
        if p.is_file() and not any(part in SKIP_DIRS for part in rel.parts[:-1]):
            out.append(rel.as_posix())
    return sorted(out)


def text_files(root: pathlib.Path = ROOT) -> Iterable[Tuple[str, str]]:
    """Yield ``(relative path, text)`` of every repository file that is UTF-8 text."""
    for rel in repository_files(root):
        p = root / rel
        if p.suffix.lower() in BINARY_SUFFIXES or not p.is_file():
            continue
        data = p.read_bytes()
        if b'\0' in data[:8192]:
            continue
        try:
            yield rel, data.decode('utf-8')
        except UnicodeDecodeError:
            continue


def real_targets() -> Targets:
    """Return what the repository's docs/design.md offers."""
    return design_targets((ROOT / DESIGN).read_text(encoding='utf-8'))


# --- the checker itself, on made-up texts ---------------------------------------------------

FAKE_DESIGN = '\n'.join([
    '# fake', '', '## 1. Scope', '', '## 2. Method', '', '### 2.1 Notation', '',
    f'#### {R.title()} 1. Sense', '', '- **1a.** nothing', '- **1b.** something', '',
    f'#### {R.title()} 2. Capture', '', '## 3. Interfaces', ''])


def _fake(text: str, path: str = 'pkg/mod.py') -> List[Problem]:
    return check_text(path, text, design_targets(FAKE_DESIGN))


def test_fake_design_is_parsed():
    t = design_targets(FAKE_DESIGN)
    assert t.sections == {'1', '2', '2.1', '3'}
    assert t.rules == {'1', '1a', '1b', '2'}


@pytest.mark.parametrize('text', [
    'see docs/design.md section ' + '2.1 for h',
    'docs/design.md sec. 3, docs/design.md sections 1 and 2',
    f'docs/design.md {R} 1b; docs/design.md {R}s 1-2; docs/design.md {R}s 1a, 1b and 2',
    f'docs/design.md {R}s 1a-1b',
    '[docs/design.md](docs/design.md) section 3',
    '# wrapped in a comment: docs/design.md\n# section 2',
    "the paper's sec. III.A, its eq. 7 and Table 1",
])
def test_checker_accepts_citations_of_existing_targets(text):
    assert _fake(text) == []


@pytest.mark.parametrize('text, missing', [
    ('docs/design.md section ' + '9', 'section 9'),
    ('docs/design.md sec. ' + '2.7', 'section 2.7'),
    ('docs/design.md sections 1 and ' + '4', 'section 4'),
    (f'docs/design.md {R} ' + '1c', f'{R} 1c'),
    (f'docs/design.md {R}s 1-' + '3', f'{R} 3'),
    ('# wrapped: docs/design.md\n# section ' + '8', 'section 8'),
])
def test_checker_fails_a_citation_of_a_missing_target(text, missing):
    problems = _fake(text)
    assert len(problems) == 1, problems
    assert f'has no {missing}' in problems[0].why


@pytest.mark.parametrize('text', [
    f'{D}.md section 3',
    f'{D} sec. 3',
    f'{D} section 3',
    f'{R} 4b',
    f'{R}s 1-7 of the {D}',
    f'section 4 of the {D}',
    f'outside the {D} table',
    f'the {D} topics',
    'issue ' + '6',
    'see /work/' + 'shar' + 'ed/x.md',
    'the paper, ' + 'see' + 'ds/000.txt',
])
def test_checker_fails_every_other_citation_form(text):
    assert _fake(text), f'{text!r} was not reported'


def test_checker_reports_the_line():
    problems = _fake('one\ntwo\nthree ' + D + ' sec. 3\n')
    assert [p.line for p in problems] == [3]


def test_bare_references_count_inside_the_design_document_only():
    text = f'by {R} 1a and section 2.1; see {R} ' + '7'
    problems = check_text(DESIGN, text, design_targets(FAKE_DESIGN))
    assert [p.why for p in problems] == [f'docs/{D}.md has no {R} 7']
    assert len(_fake(text)) == 2  # elsewhere both bare rule numbers are non-canonical


def test_pending_strings_are_left_alone_and_nothing_else():
    text = f'(x of {D} sec. 3)\n{D} sec. 4'
    problems = check_text('docs/x.md', text, design_targets(FAKE_DESIGN),
                          pending=(f'(x of {D} sec. 3)',))
    assert [p.line for p in problems] == [2]


# --- the repository ---------------------------------------------------------------------------

def test_design_document_has_its_stable_sections_and_rules():
    text = (ROOT / DESIGN).read_text(encoding='utf-8')
    for heading in ('## 1. Scope', '## 2. Layers', '## 3. The per-tick method',
                    '## 4. Status words', '## 5. Fixed interfaces',
                    '## 6. Facts about the platform'):
        assert re.search(rf'(?m)^{re.escape(heading)}$', text), heading
    t = design_targets(text)
    assert {str(n) for n in range(1, 8)} <= t.rules
    assert {'1a', '1c', '2a', '2b', '4a', '4b', '6a', '6c', '6e', '6f'} <= t.rules
    for sub in t.rules:
        assert sub.rstrip('abcdefghijklmnopqrstuvwxyz') in t.rules, sub


def test_every_citation_points_into_docs_design():
    targets = real_targets()
    problems: List[Problem] = []
    for rel, text in text_files():
        problems += check_text(rel, text, targets, PENDING.get(rel, ()))
    assert not problems, 'bad citations:\n' + '\n'.join(map(str, problems))


def test_the_scan_sees_the_citations():
    """The scan is not vacuous: the tree cites docs/design.md many times, the README too."""
    texts = dict(text_files())
    assert 'README.md' in texts and 'chase_planner/core/pursuit.py' in texts
    assert count_citations(texts['README.md']) >= 2
    assert sum(count_citations(t) for t in texts.values()) >= 20


def test_pending_exemptions_are_still_needed():
    for rel, strings in PENDING.items():
        path = ROOT / rel
        text = path.read_text(encoding='utf-8') if path.is_file() else ''
        for s in strings:
            assert s in text, (f'{rel} no longer contains {s!r}: remove it from PENDING in '
                               'test/test_citations.py')
