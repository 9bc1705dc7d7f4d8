"""
What the docs, the Makefile and the package's metadata name is there, and agrees.

A file path that a page, the Makefile or a requirements comment names must exist in the
repository. The version in package.xml, setup.py and the CHANGELOG's last release is one.

"""

import pathlib
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

REPO = pathlib.Path(__file__).resolve().parents[2]
PACKAGE = REPO / 'helicoid_sim'
# The CHANGELOG is left out: history names files as they were then.
SCANNED = ('README.md', 'Makefile', 'requirements.txt', 'requirements-noble.txt')
EXTENSIONS = 'py|md|yaml|txt|xml|rviz|cfg|ini|png|csv|json|bash|sh'
# A bare name with one of these is a file the user's command writes (traj.csv, fig.png).
# The repository's own data files are named with their folder (docs/design.png).
USER_DATA = ('.csv', '.json', '.png')
# Paths that a build, a run or a ROS install makes, not the repository.
GENERATED = ('install/', 'build/', 'log/', '.venv/', 'share/', 'docs/parameters.md.tmp',
             'helicoid_sim/core/__pycache__')
# A file inside every rosbag2 bag, named where the docs say what a bag holds.
BAG_FILES = ('metadata.yaml',)
# The repository cloned into a ROS workspace, as the system-ROS steps do.
WORKSPACE_CLONE = 'src/helicoid_sim/'


def _tracked_files():
    listed = subprocess.run(['git', 'ls-files'], cwd=REPO, capture_output=True, text=True,
                            check=True)
    return [pathlib.Path(line) for line in listed.stdout.splitlines()]


def _scanned_text(name):
    """Return the text of a scanned file, only the comments of a requirements file."""
    text = (REPO / name).read_text(encoding='utf-8')
    if name.startswith('requirements'):
        text = '\n'.join(line for line in text.splitlines() if line.startswith('#'))
    # A shell or make expansion, $(...) and what follows it, is not a repository path.
    return re.sub(r'\$+\([^)]*\)\S*', ' ', text)


def named_paths(text, roots):
    """
    Return the tokens of text that name a file.

    A token names a file when it ends in a file extension, or when it has a slash and its
    first part is a top-level entry of the repository (or a layer of the package). Units
    (m/s), message types (std_msgs/msg/Float64), topics (/pose) and URLs are not paths.

    """
    found = set()
    for token in re.findall(r'[^\s`\'"()\[\],;:<>|{}]+', text):
        token = token.split('#')[0].rstrip('.')
        if not token or '://' in token or token.startswith(('/', '~')):
            continue
        if re.fullmatch(rf'[\w./*-]+\.(?:{EXTENSIONS})', token) or \
                ('/' in token and token.split('/')[0] in roots):
            found.add(token)
    return found


def _exists(token, page, names):
    path = token.rstrip('/')
    if path.startswith(GENERATED) or path in BAG_FILES:
        return True
    if '/' not in path:
        return path in names or path.endswith(USER_DATA)
    path = path.removeprefix(WORKSPACE_CLONE)
    # From the root, from the page's folder, or inside the package (core/engine.py).
    bases = (REPO, (REPO / page).parent, PACKAGE)
    return any(list(base.glob(path)) if '*' in path else (base / path).exists()
               for base in bases)


def test_every_path_the_docs_makefile_and_requirements_name_exists():
    files = _tracked_files()
    names = {f.name for f in files} | {d.name for f in files for d in f.parents}
    roots = {f.parts[0] for f in files} | {'core', 'design', 'ros', 'viz', 'cli'}
    pages = [*SCANNED, *(str(f) for f in files if f.parts[0] == 'docs' and f.suffix == '.md')]
    missing = [f'{page}: {token}' for page in pages
               for token in sorted(named_paths(_scanned_text(page), roots))
               if not _exists(token, page, names)]
    assert missing == []


def test_the_scan_finds_paths_and_leaves_units_alone():
    roots = {'helicoid_sim', 'test', 'core'}
    text = ('`core/engine.py` and test/cli/test_fit.py, see docs/node.md#time. '
            'Speeds in m/s, std_msgs/msg/Float64 on /pose, https://example.org/a.py.')
    assert named_paths(text, roots) == {'core/engine.py', 'test/cli/test_fit.py',
                                        'docs/node.md'}
    files = _tracked_files()
    names = {f.name for f in files}
    assert not _exists('test/test_report.py', 'Makefile', names)
    assert not _exists('_kernel.py', 'README.md', names)
    assert _exists('core/engine.py', 'README.md', names)
    anchors = _anchors(REPO / 'docs' / 'model.md')
    assert '10-a-blade-whose-speed-changes-the-ramp' in anchors
    assert '10-a-blade-whose-speed-changes' not in anchors


def _released_version():
    changelog = (REPO / 'CHANGELOG.md').read_text(encoding='utf-8')
    return re.search(r'^## (\d+\.\d+\.\d+) ', changelog, re.MULTILINE).group(1)


def test_the_versions_agree():
    package_xml = ElementTree.parse(REPO / 'package.xml').getroot().findtext('version')
    setup_py = subprocess.run([sys.executable, 'setup.py', '--version'], cwd=REPO,
                              capture_output=True, text=True, check=True)
    assert (package_xml, setup_py.stdout.split()[-1]) == (_released_version(),) * 2


def _anchors(page):
    """Return the anchors of a page's headings, as GitHub makes them."""
    anchors = set()
    for heading in re.findall(r'^#+ (.+)$', page.read_text(encoding='utf-8'), re.MULTILINE):
        slug = re.sub(r'[^\w\- ]', '', heading.strip().lower()).replace(' ', '-')
        anchors.add(slug)
    return anchors


def test_every_link_to_a_heading_finds_it():
    pages = [REPO / 'README.md', REPO / 'CHANGELOG.md', *(REPO / 'docs').rglob('*.md')]
    broken = []
    for page in pages:
        text = re.sub(r'```.*?```', '', page.read_text(encoding='utf-8'), flags=re.DOTALL)
        for target, anchor in re.findall(r'\]\(([^)#\s]*)#([^)\s]+)\)', text):
            linked = (page.parent / target).resolve() if target else page
            if '://' not in target and anchor not in _anchors(linked):
                broken.append(f'{page.relative_to(REPO)}: {target}#{anchor}')
    assert broken == []
