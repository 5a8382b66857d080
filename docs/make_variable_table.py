"""Write the variable table of docs/fmu.md from the FMU's variable table (fmu_src/OffroadTire.py VARIABLES).

    python docs/make_variable_table.py          # rewrite the table in docs/fmu.md
    python docs/make_variable_table.py --check  # exit 1 if docs/fmu.md differs (tests/test_docs.py does this)

The table is the documented interface contract, so it is generated from the one source the FMU is built from.
"""

import argparse
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "fmu.md"
HEADER = "| name | type | causality | variability | unit | range | start | meaning |\n|---|---|---|---|---|---|---|---|\n"


def _variables():
    sys.path.insert(0, str(ROOT / "fmu_src"))
    spec = importlib.util.spec_from_file_location("OffroadTire_doc", ROOT / "fmu_src" / "OffroadTire.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.VARIABLES


def _number(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def table() -> str:
    rows = []
    for name, typ, causality, variability, unit, low, high, start, text in _variables():
        bounds = f"[{_number(low)}, {_number(high)}]" if low is not None or high is not None else ""
        bounds = bounds.replace("[None,", "(-inf,").replace(", None]", ", inf)")
        shown = "" if start is None else (_number(start) if not isinstance(start, str) else start)
        rows.append(f"| `{name}` | {typ} | {causality} | {variability} | {unit or ''} | {bounds} | {shown} | "
                    f"{text.replace('|', chr(92) + '|')} |")
    return HEADER + "\n".join(rows) + "\n"


def replaced(doc: str) -> str:
    start = doc.index(HEADER)
    end = doc.index("\n\n", start)
    return doc[:start] + table() + doc[end + 1:]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare, exit 1 on a difference")
    args = parser.parse_args()
    doc = DOC.read_text()
    new = replaced(doc)
    if args.check:
        if new != doc:
            print("docs/fmu.md variable table differs from VARIABLES: run python docs/make_variable_table.py")
            return 1
        return 0
    DOC.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
