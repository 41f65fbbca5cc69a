"""a2.runs.progress: rows as text, and where two runs' rows first differ."""

from a2.runs.progress import first_difference, read_rows, rows_to_csv

ROWS = [{"epoch": 1, "wall_s": 1.5, "test_success": 0.1, "loss_critic": 0.25},
        {"epoch": 2, "wall_s": 3.0, "test_success": 0.2, "loss_critic": 0.125}]


def rows(tmp_path, rs, name="p.csv"):
    (tmp_path / name).write_text(rows_to_csv(rs))
    return read_rows(tmp_path / name)


def test_equal_rows_have_no_difference_and_wall_clock_is_ignored(tmp_path):
    slower = [{**r, "wall_s": r["wall_s"] * 2} for r in ROWS]
    assert first_difference(rows(tmp_path, ROWS), rows(tmp_path, slower, "q.csv"), 2) is None


def test_the_first_difference_is_by_epoch_then_column(tmp_path):
    other = [ROWS[0], {**ROWS[1], "test_success": 0.3, "loss_critic": 0.5}]
    got = first_difference(rows(tmp_path, ROWS), rows(tmp_path, other, "q.csv"), 2)
    assert got == "epoch 2, column test_success: committed 0.2, retrained 0.3"
    assert first_difference(rows(tmp_path, ROWS), rows(tmp_path, other, "q.csv"), 1) is None


def test_a_last_bit_difference_counts(tmp_path):
    other = [{**ROWS[0], "loss_critic": 0.25 + 2**-54 * 2}, ROWS[1]]
    assert "loss_critic" in first_difference(rows(tmp_path, ROWS), rows(tmp_path, other, "q.csv"), 1)


def test_a_missing_column_or_row_is_a_difference(tmp_path):
    fewer = [{k: v for k, v in r.items() if k != "loss_critic"} for r in ROWS]
    assert "column loss_critic: committed 0.25, retrained (no such column)" in first_difference(
        rows(tmp_path, ROWS), rows(tmp_path, fewer, "q.csv"), 1)
    assert first_difference(rows(tmp_path, ROWS), rows(tmp_path, ROWS[:1], "q.csv"), 2) == \
        "epoch 2: the retrained run has only 1 rows"
