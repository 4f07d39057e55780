"""How pytest-xdist's `--dist loadgroup` (pyproject's addopts) shares the suite between workers:
the tests of each family of command-line runs are one group, so one worker makes those runs
once; every other module is a group of its own, so its module fixtures compile once; the
longest groups go first.
"""

import pytest
from command_line_runs import CLI_GROUPS


def _cli_group(item) -> str | None:
    fixtures = set(getattr(item, "fixturenames", ()))
    return next((group for group, names in CLI_GROUPS.items() if names & fixtures), None)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list) -> None:
    """Tests of the command-line runs are slow (end to end through subprocesses) and grouped by
    the runs they read, for pytest-xdist's `--dist loadgroup`, so one worker makes each run once;
    every other module is a group of its own, so its module fixtures compile once. The groups
    with slow tests go first, the command-line ones before all (the longest work first keeps
    both workers busy to the end); a stable sort keeps the order within each."""
    groups = {}
    for item in items:
        cli_group = _cli_group(item)
        if cli_group:
            item.add_marker(pytest.mark.slow)
        groups[item] = cli_group or item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(groups[item]))
    slow_groups = {groups[item] for item in items if item.get_closest_marker("slow")}
    rank = {group: i for i, group in enumerate(CLI_GROUPS)}
    items.sort(
        key=lambda item: (rank.get(groups[item], len(rank)), groups[item] not in slow_groups)
    )
