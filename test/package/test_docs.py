"""
The documentation as a newcomer reads it.

A short README that links every page, pages that say what the code does (the generated
parameter reference, the node's topics), and nothing that points outside the repository.

"""

import re

from helicoid_sim.cli.params import parameters_page
from helicoid_sim.core import PARAMETERS
from helicoid_sim.parameters.table import NODE_PARAMETERS
from helicoid_sim.ros.topics import CLOCK, DIAGNOSTICS, OMEGA_CMD, TOPICS
from helpers import REPO

README = REPO / 'README.md'
DOCS = REPO / 'docs'
TEXT_SUFFIXES = ('.py', '.md', '.yaml', '.cfg', '.xml', '.txt', '.rviz', '')


def _tracked_text_files():
    skip = {'.git', '.venv', 'build', 'install', 'log', '__pycache__', '.pytest_cache',
            '.hypothesis'}
    for path in REPO.rglob('*'):
        if path.is_file() and not skip & set(path.relative_to(REPO).parts) and \
                path.suffix in TEXT_SUFFIXES:
            yield path


def test_the_parameter_reference_is_the_generated_page():
    page = (DOCS / 'parameters.md').read_text(encoding='utf-8')
    assert page == parameters_page(), 'docs/parameters.md is stale: run make docs'
    for spec in PARAMETERS + NODE_PARAMETERS:  # the generator wrote each (not an empty page)
        assert f'| `{spec.name}` |' in page, spec.name


def test_the_readme_is_short_and_links_every_page():
    readme = README.read_text(encoding='utf-8')
    # A door, not the manual: short, and no prose crammed past 99 columns to stay short.
    assert len(readme.splitlines()) <= 300
    prose = re.sub(r'```.*?```', '', readme, flags=re.DOTALL)
    assert [line for line in prose.splitlines() if len(line) > 99] == []
    linked = set(re.findall(r'\]\((docs/[\w./-]+?\.md)(?:#[\w-]+)?\)', readme))
    pages = {str(p.relative_to(REPO)) for p in DOCS.rglob('*.md')}
    assert pages - linked == set(), 'pages the README does not link'
    assert '(CHANGELOG.md)' in readme
    for command in ('make test', 'make run', 'pytest -m "not ros"', 'helicoid-sim',
                    '(docs/node.md#set-up-with-a-system-ros)'):
        assert command in readme, command


def test_the_readme_repeats_no_block_of_a_page():
    # The README links the page that owns a block; a copy would drift from it.
    readme = README.read_text(encoding='utf-8')
    blocks = re.findall(r'```\w*\n(.*?)```', readme, flags=re.DOTALL)
    assert blocks, 'the README shows the two commands'
    pages = {p: p.read_text(encoding='utf-8') for p in DOCS.rglob('*.md')}
    repeated = [f'{p.relative_to(REPO)}: {block.splitlines()[0]}' for block in blocks
                for p, text in pages.items() if block.strip() in text]
    assert repeated == []


def test_every_link_between_pages_leads_to_a_file():
    broken = []
    for page in [README, REPO / 'CHANGELOG.md', *DOCS.rglob('*.md')]:
        for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', page.read_text('utf-8')):
            if '://' not in target and not (page.parent / target).exists():
                broken.append(f'{page.relative_to(REPO)}: {target}')
    assert broken == []


def test_the_node_page_has_a_row_for_every_topic():
    node = (DOCS / 'node.md').read_text(encoding='utf-8')
    for topic in TOPICS + (CLOCK, DIAGNOSTICS, OMEGA_CMD):  # published, and the command
        assert f'| `{topic.name}` | {topic.type} |' in node, topic.name
    assert 'ros2 launch helicoid_sim helicoid_sim.launch.py' in node
    for command in ('colcon build', 'source install/setup.bash', 'ros2 bag record',
                    'ros2 run helicoid_sim sim_node --ros-args --params-file'):
        assert command in node, command


def test_nothing_cites_a_file_outside_the_repository():
    # The model's notes are docs/model.md; no code, test or page may send a reader elsewhere.
    outside = re.compile(r'physics\.md|\.\./shared|/work/|ros_conventions\.md|style\.md')
    found = [f'{p.relative_to(REPO)}:{n}' for p in _tracked_text_files()
             for n, line in enumerate(p.read_text('utf-8', 'replace').splitlines(), 1)
             if outside.search(line) and p.name != 'test_docs.py']
    assert found == []
