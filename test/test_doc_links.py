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
The documents' links lead somewhere, and the README stays short.

Every Markdown link and image in README.md, docs/*.md and config/tracks/README.md points at a
file of the repository and, with a ``#fragment`` into a Markdown file, at a heading it has, by
GitHub's anchor rules: the heading's text without its Markdown (code spans, emphasis, link
targets), lower-cased, every character but letters, digits, ``_``, ``-`` and spaces removed,
spaces made ``-``; a repeated anchor gets ``-1``, ``-2``, ... Links out of the repository
(``http:``, ``https:``, ``mailto:``) are not followed.
"""

from pathlib import Path
import re
from typing import Dict, List, Optional, Set, Tuple

import pytest

REPO = Path(__file__).resolve().parents[1]
#: the README a newcomer reads in five minutes: about 150 lines
README_MAX_LINES = 170


def documents() -> List[Path]:
    """Return the documents whose links are checked."""
    return [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md')),
            REPO / 'config' / 'tracks' / 'README.md']


def _without_fences(text: str) -> str:
    """Blank fenced code blocks (a ``#`` line in them is no heading), keeping the line count."""
    return re.sub(r'(?ms)^(`{3,}|~{3,}).*?^\1[ \t]*$', lambda m: '\n' * m.group(0).count('\n'),
                  text)


def _without_code(text: str) -> str:
    """Blank fenced code blocks and code spans (their brackets are not links)."""
    return re.sub(r'`[^`\n]*`', lambda m: ' ' * len(m.group(0)), _without_fences(text))


def github_anchor(heading: str) -> str:
    """
    Return the anchor GitHub gives a heading.

    :param heading: the heading's text, without the leading ``#``
    """
    text = re.sub(r'!?\[([^\]]*)\]\([^)]*\)', r'\1', heading)    # links: their text
    text = text.replace('`', '')
    text = re.sub(r'(\*\*|__|\*|_)(\S(?:.*?\S)?)\1', r'\2', text)  # emphasis
    text = text.strip().lower()
    text = re.sub(r'[^\w\- ]', '', text)
    return text.replace(' ', '-')


def anchors(text: str) -> Set[str]:
    """Return every anchor of a Markdown text's headings (repeats numbered as GitHub does)."""
    seen: Dict[str, int] = {}
    out: Set[str] = set()
    for m in re.finditer(r'(?m)^#{1,6}[ \t]+(.+?)[ \t]*#*[ \t]*$', _without_fences(text)):
        base = github_anchor(m.group(1))
        n = seen.get(base, 0)
        seen[base] = n + 1
        out.add(base if n == 0 else f'{base}-{n}')
    return out


_LINK = re.compile(r'!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\)')


def links(text: str) -> List[Tuple[int, str]]:
    """Return ``(line, target)`` of every inline link and image outside code."""
    scan = _without_code(text)
    return [(scan.count('\n', 0, m.start()) + 1, m.group(1)) for m in _LINK.finditer(scan)]


def broken_links(path: Path, text: Optional[str] = None) -> List[str]:
    """
    Return the links of one document that lead nowhere, as ``file:line: target: why``.

    :param path: the document
    :param text: its text (default: read from ``path``)
    """
    if text is None:
        text = path.read_text(encoding='utf-8')
    rel = path.relative_to(REPO).as_posix()
    bad = []
    for line, target in links(text):
        if re.match(r'[a-z][a-z0-9+.-]*:', target, re.I):
            continue                                    # http:, https:, mailto:
        file_part, _, fragment = target.partition('#')
        dest = (path.parent / file_part).resolve() if file_part else path
        where = f'{rel}:{line}: {target}'
        try:
            dest.relative_to(REPO)
        except ValueError:
            bad.append(f'{where}: outside the repository')
            continue
        if not dest.exists():
            bad.append(f'{where}: no such file')
        elif fragment and dest.suffix == '.md' and fragment not in anchors(
                dest.read_text(encoding='utf-8')):
            bad.append(f'{where}: no heading with that anchor')
    return bad


@pytest.mark.parametrize('path', documents(), ids=lambda p: p.relative_to(REPO).as_posix())
def test_every_link_points_at_a_file_or_heading_that_exists(path):
    bad = broken_links(path)
    assert not bad, 'broken links:\n' + '\n'.join(bad)


def test_the_readme_is_short():
    lines = (REPO / 'README.md').read_text(encoding='utf-8').splitlines()
    assert len(lines) < README_MAX_LINES, f'README.md has {len(lines)} lines'


def test_the_documents_link_to_each_other():
    """The check is not vacuous: the README and the index link into docs/ by file and heading."""
    readme = [t for _, t in links((REPO / 'README.md').read_text(encoding='utf-8'))]
    assert 'docs/guide.md' in readme and 'docs/index.md' in readme
    assert any('#' in t for t in readme)
    index = [t for _, t in links((REPO / 'docs' / 'index.md').read_text(encoding='utf-8'))]
    for doc in ('guide', 'design', 'architecture', 'benchmarks', 'reliability'):
        assert f'{doc}.md' in index, doc


@pytest.mark.parametrize('heading, anchor', [
    ('Planning core (`chase bench --core`)', 'planning-core-chase-bench---core'),
    ('Exact pursuit: visibility against Shortest Leap, per tick, side by side',
     'exact-pursuit-visibility-against-shortest-leap-per-tick-side-by-side'),
    ('18.7 The demo with a body', '187-the-demo-with-a-body'),
    ('A **bold** [link](x.md) and_snake', 'a-bold-link-and_snake'),
    ('Record, replay and plot', 'record-replay-and-plot'),
])
def test_github_anchor_rules(heading, anchor):
    assert github_anchor(heading) == anchor


def test_a_repeated_heading_is_numbered_and_code_is_not_a_heading():
    text = '# Goals\n\n## Goals\n\n```sh\n# not a heading\n```\n\n## The `chase` command\n'
    assert anchors(text) == {'goals', 'goals-1', 'the-chase-command'}


def test_a_broken_link_is_found():
    text = ('[a](index.md#no-such-heading) [b](no-such-file.md) [c](../README.md#quick-start)\n'
            '`[d](in-code.md)` [e](../../outside.md)\n')
    bad = broken_links(REPO / 'docs' / 'guide.md', text)
    assert len(bad) == 3, bad
    assert 'no heading' in bad[0] and 'no such file' in bad[1] and 'outside' in bad[2]
