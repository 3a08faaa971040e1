"""The README's Python example runs as written and prints what its comments say."""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def expectations(code: str) -> list[str]:
    """The printed value each ``print(...)  # VALUE: words`` line of `code` promises."""
    out = []
    for line in code.splitlines():
        m = re.match(r"\s*print\(.*\)\s*#\s*(.*)$", line)
        if m:
            out.append(m.group(1).split(": ")[0].strip())
    return out


def matches(printed: str, want: str) -> bool:
    """``~4e-8 m``: the printed number within 15 %; otherwise ``...`` stands for the digits
    left out (the printed text starts with the first piece and holds the others in order)."""
    if want.startswith("~"):
        value, target = float(printed.split()[0]), float(want[1:].split()[0])
        return abs(value - target) <= 0.15 * abs(target)
    pieces = want.split("...")
    if not printed.startswith(pieces[0]):
        return False
    at = len(pieces[0])
    for p in pieces[1:]:
        at = printed.find(p, at)
        if at < 0:
            return False
        at += len(p)
    return True


def test_readme_python_example_prints_its_comments(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "no python example in the README"
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
        printed = capsys.readouterr().out.splitlines()
        wants = expectations(code)
        assert wants and len(printed) == len(wants), (printed, wants)
        for got, want in zip(printed, wants):
            assert matches(got, want), f"README promises {want!r}, the example printed {got!r}"


def test_the_matcher_can_fail():
    assert matches("(5801,) (5801, 3) 1050.3489", "(5801,) (5801, 3) 1050.3...")
    assert not matches("(5801,) (5801, 3) 1051.3489", "(5801,) (5801, 3) 1050.3...")
    assert matches("4.39e-08", "~4e-8") and not matches("6e-08", "~4e-8")
    assert not matches("0.0632 [0.02 0.03 0.02]", "0.0632... [0.02 0.02 0.02]")
