import copy
import os
import tomllib

import pytest

from piezocrawl.config import preset_path

# ----------------------------------------------------------------- both cores (pytest-xdist)
# The README's ``python -m pytest -q`` (the command CI runs) uses one worker per core when
# pytest-xdist is installed (the test extra installs it), and runs serially without it: a
# bare ``-n auto`` in pyproject's addopts would make pytest refuse to start where xdist is
# not installed. Left alone: an explicit ``-n``/``--numprocesses`` (``-n 0`` is serial),
# ``--dist``, ``-p no:xdist``, ``--pdb`` and ``--collect-only``, and PIEZOCRAWL_TEST_WORKERS=0
# (serial without editing the command). Tests that must share one process (one server for
# the serve API and browser tests) carry an ``xdist_group`` mark, honoured by
# ``--dist loadgroup``, the mode set here.
WORKERS_ENV = "PIEZOCRAWL_TEST_WORKERS"


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    option = config.option
    workerinput = getattr(config, "workerinput", None)
    if workerinput is not None:
        # a worker parses the command line as typed, without the --dist set below, and
        # would send no xdist_group names (its groups then ignored): pytest_configure_node
        if workerinput.get(_LOADGROUP):
            option.loadgroup = True
        return
    if (
        not config.pluginmanager.hasplugin("xdist")
        or os.environ.get("PYTEST_XDIST_WORKER")
        or getattr(option, "numprocesses", None) is not None
        or getattr(option, "dist", "no") != "no"
        or getattr(option, "tx", None)
        or option.usepdb
        or option.collectonly
    ):
        return
    wanted = os.environ.get(WORKERS_ENV, "auto").strip() or "auto"
    if wanted != "auto":
        try:
            wanted = int(wanted)
        except ValueError:
            raise pytest.UsageError(
                f"{WORKERS_ENV}={wanted!r}: expected 'auto' or a whole number of workers >= 0"
            ) from None
        if wanted < 0:
            raise pytest.UsageError(
                f"{WORKERS_ENV}={wanted}: expected 'auto' or a whole number of workers >= 0"
            )
        if wanted == 0:
            return
    option.numprocesses = wanted
    option.dist = "loadgroup"


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """Tell each worker the distribution mode chosen here (see pytest_cmdline_main)."""
    node.workerinput[_LOADGROUP] = node.config.getvalue("dist") == "loadgroup"


_LOADGROUP = "piezocrawl_loadgroup"

GROUPED_FILES = (
    "test_hypotheses.py",
    "test_kernel.py",
    "test_readout.py",
    "test_reproduce.py",
    "test_uncertainty_reproduce.py",
)
"""Files whose module-scoped fixtures solve for a minute or more (a quick reproduce
run, every recorded solve, the readout cases): each runs on one worker, its fixtures
computed once rather than once per worker (xdist_group by file name, so that files
other helpers own need no edit)."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = item.path.name
        if name in GROUPED_FILES and not any(item.iter_markers("xdist_group")):
            item.add_marker(pytest.mark.xdist_group(name.removesuffix(".py")))


WARM_UP_FROM = 100
"""Tests in a distributed run from which the kernels are compiled before any runs."""
_warmed = False


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_node_collection_finished(node, ids):
    """Under xdist, compile the numba kernels once, here in the controller, when the
    first worker has collected and before any test is handed out: on a fresh install
    each worker would otherwise compile the same kernels at the same time (~50 s of
    both cores) and write the same on-disk cache files together, which numba does not
    guard (numba/numba#4807). With the cache warm this only loads it (a few seconds);
    a run of fewer than WARM_UP_FROM tests skips it."""
    global _warmed
    if _warmed or len(ids) < WARM_UP_FROM:
        return
    _warmed = True
    import warnings

    from piezocrawl import _beam, load_robot, solve
    from piezocrawl.dynamics import simulate_dynamics
    from piezocrawl.gait import paper_gait, simulate_gait

    if not _beam.compiled():  # PIEZOCRAWL_PURE_PYTHON=1: nothing to compile
        return
    robot = load_robot("paper")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # the serve workers' warm-up set (flats, points, and since 24 Dec a set that
        # reaches the bounded fallback, which [2]*5 no longer does), a gait (warm
        # starts, the layout changes' lean rounds) and a short dynamics run
        for v in ([300, 300, 1000, 300, 300], [0] * 5, [2] * 5, [300, 0, 1000, 0, 300],
                  [13.905, 191.862, 161.388, 73.443, 78.822]):
            solve(robot, v)
        simulate_gait(robot, paper_gait(robot), cycles=1, mu=0.3)
        simulate_dynamics(robot, "forward", 10.0, cycles=1, settle_cycles=0)


@pytest.fixture
def paper_dict():
    """A fresh, editable copy of the paper preset as parsed TOML."""
    return copy.deepcopy(tomllib.loads(preset_path("paper").read_text()))


@pytest.fixture
def paper_text():
    return preset_path("paper").read_text()
