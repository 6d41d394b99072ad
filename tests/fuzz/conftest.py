"""Print how many inputs each fuzz suite tried, so a run states its count."""

from fuzz_support import TRIED


def pytest_terminal_summary(terminalreporter):
    if TRIED:
        terminalreporter.section("fuzz inputs tried")
        for suite, count in sorted(TRIED.items()):
            terminalreporter.write_line(f"{suite}: {count}")
        # "suite (outcome)" lines count a part of their suite's inputs
        terminalreporter.write_line(f"total: {sum(n for s, n in TRIED.items() if ' (' not in s)}")
