"""Fail unless every name in ``prescribed.__all__`` has an entry in the built API reference.

Run after ``mkdocs build``: ``python tools/check_api_docs.py site/api/index.html``.
"""

import re
import sys

import prescribed


def main(path: str) -> int:
    with open(path, encoding="utf-8") as handle:
        ids = set(re.findall(r'id="(prescribed\.[A-Za-z_0-9.]+)"', handle.read()))
    missing = [
        name
        for name in prescribed.__all__
        if f"prescribed.{name}" not in ids and not any(i.endswith(f".{name}") for i in ids)
    ]
    if missing:
        print(f"{path}: no API entry for {', '.join(missing)}", file=sys.stderr)
        return 1
    print(f"{path}: every one of the {len(prescribed.__all__)} public names has an entry")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "site/api/index.html"))
