"""``crawl paper turning --out DIR`` writes the table it prints to ``DIR/turning.md``."""

from __future__ import annotations

from crawl_agents.cli import main


def test_turning_writes_the_table_it_prints(tmp_path, capsys):
    main(["paper", "turning", "--steps", "1", "--cycles", "1", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    table = (tmp_path / "out" / "turning.md").read_text()
    assert table.startswith("Turn per cycle (rad), 1 steps per phase, cycle 1 of 1")
    assert out == table + f"wrote {tmp_path / 'out'}/: turning.md\n"
