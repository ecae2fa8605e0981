"""Progress lines on stderr: coarse in logs, silent when quiet, no repeated final line."""

import io

from appear_cli.progress import Progress


def test_quiet_writes_nothing():
    buf = io.StringIO()
    with Progress("x", total=3, quiet=True, stream=buf) as p:
        p.advance(3)
    assert buf.getvalue() == ""


def test_log_gets_one_final_line():
    buf = io.StringIO()
    p = Progress("fit", total=2, stream=buf, min_interval=0.0)
    p.advance(1)
    p.advance(1)
    p.close()
    lines = buf.getvalue().splitlines()
    assert lines[0].startswith("fit: 1/2 (50%)")
    assert lines[-1].startswith("fit: 2/2 (100%)")
    assert len(lines) == 2


def test_final_line_written_when_last_step_was_throttled():
    buf = io.StringIO()
    p = Progress("fit", total=10, stream=buf, min_interval=3600)
    p.advance(10)
    p.close()
    lines = buf.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fit: 10/10 (100%)")


def test_intermediate_lines_give_the_time_left_at_the_mean_rate():
    buf = io.StringIO()
    p = Progress("fit", total=4, stream=buf, min_interval=0.0)
    p._start -= 10.0  # as if the first step took 10 s
    p.advance(1)
    p.advance(3)
    p.close()
    first, last = buf.getvalue().splitlines()
    # 10 s for 1 of 4 steps: 30 s left at that rate (a little more, the clock moved on)
    left = first.split("about ")[1].split(" left")[0]
    assert left in ("30s", "31s")
    assert "left" not in last


def test_format_duration():
    from appear_cli.progress import format_duration

    assert format_duration(0.4) == "0s"
    assert format_duration(59.6) == "1m00s"
    assert format_duration(185) == "3m05s"
    assert format_duration(3725) == "1h02m"
