"""The docs hold together: a short README, every doc linked, every relative link resolves."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
README_MAX_LINES = 200


def doc_files() -> list[Path]:
    return [ROOT / 'README.md', ROOT / 'bags' / 'README.md', ROOT / 'layouts' / 'README.md',
            *sorted((ROOT / 'docs').glob('*.md')), *sorted((ROOT / 'src').glob('*/README.md'))]


def without_code(text: str) -> str:
    return re.sub(r'```.*?```', '', text, flags=re.S)


def anchors(path: Path) -> set[str]:
    """GitHub's heading anchors of a Markdown file."""
    out = set()
    for heading in re.findall(r'^#+ (.*)$', without_code(path.read_text()), flags=re.M):
        out.add(re.sub(r'[^\w\- ]', '', heading.strip().lower()).replace(' ', '-'))
    return out


def broken_links(path: Path) -> list[str]:
    bad = []
    for link in re.findall(r'\]\(([^)\s]+)\)', without_code(path.read_text())):
        if re.match(r'[a-z]+:', link):
            continue
        target_text, _, anchor = link.partition('#')
        target = (path.parent / target_text).resolve() if target_text else path
        if not target.exists():
            bad.append(f'{path.relative_to(ROOT)}: missing {link}')
        elif anchor and target.suffix == '.md' and anchor not in anchors(target):
            bad.append(f'{path.relative_to(ROOT)}: no heading for {link}')
    return bad


def test_readme_is_short():
    lines = (ROOT / 'README.md').read_text().count('\n')
    assert lines <= README_MAX_LINES, f'README.md has {lines} lines'


def test_every_relative_link_resolves():
    bad = [problem for path in doc_files() if path.exists() for problem in broken_links(path)]
    assert not bad, '\n'.join(bad)


def test_readme_links_every_doc_and_package():
    readme = (ROOT / 'README.md').read_text()
    missing = [f'docs/{d.name}' for d in sorted((ROOT / 'docs').glob('*.md'))
               if f'](docs/{d.name})' not in readme]
    missing += [str(r.relative_to(ROOT)) for r in sorted((ROOT / 'src').glob('*/README.md'))
                if f']({r.relative_to(ROOT)})' not in readme]
    assert not missing, missing


def test_every_package_has_a_readme_and_a_description():
    for package in sorted(p.parent for p in (ROOT / 'src').glob('*/package.xml')):
        assert (package / 'README.md').exists(), package.name
        xml = (package / 'package.xml').read_text()
        description = re.search(r'<description>(.*?)</description>', xml, flags=re.S)
        assert description and len(description.group(1).split()) >= 5, package.name


def test_the_link_check_can_fail(tmp_path):
    page = tmp_path / 'page.md'
    page.write_text('# Title\n[ok](page.md#title) [gone](nowhere.md) [bad](page.md#none)\n')
    global ROOT
    saved, ROOT = ROOT, tmp_path
    try:
        assert len(broken_links(page)) == 2
    finally:
        ROOT = saved
