"""The report's own checks."""

from symhop.report import table_problems


def test_a_stray_pipe_in_a_table_cell_is_reported():
    good = "| a | b |\n|---|---|\n| x | y |\n"
    bad = "| a | b |\n|---|---|\n| x | stroke |u| <= 1 |\n"
    assert table_problems(good) == []
    problems = table_problems(bad)
    assert len(problems) == 1 and "row 3 has 4 cells, its header 2" in problems[0]
