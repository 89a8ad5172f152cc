"""tools/plot_common.py — shared helpers for horizon's plot scripts.

Each plot_*.py script is called as `/usr/bin/python3 tools/plot_X.py DATA.json OUT.png`
by `horizon experiment ... --plot DIR`; the JSON is written by the CLI and
holds every number the plot shows, so tests can check the numbers directly.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load_args():
    if len(sys.argv) != 3:
        sys.stderr.write(f"usage: {sys.argv[0]} DATA.json OUT.png\n")
        sys.exit(2)
    with open(sys.argv[1], encoding="utf-8") as f:
        return json.load(f), sys.argv[2]


def save(fig, out):
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
