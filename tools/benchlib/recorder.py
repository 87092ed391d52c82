"""The recorder's closing report, read back from its log (``record: wrote ...`` and a line per
topic: ``record:   /topic: received N, written N[, LOST n (...)]``).
"""

from __future__ import annotations


def recorder_report(log: str) -> dict:
    """``{topic: {"received": n, "lost": n}}`` from the per-topic lines of ``record``'s report; an
    unreadable count is -1.
    """
    out = {}
    for ln in log.splitlines():
        if not ln.startswith("record:   /"):
            continue
        topic = ln.split()[1].rstrip(":")
        row = out[topic] = {"received": -1, "lost": 0}
        try:
            row["received"] = int(ln.split("received")[1].split(",")[0])
        except (ValueError, IndexError):
            pass
        if "LOST" in ln:
            try:
                row["lost"] = int(ln.split("LOST")[1].split()[0].strip(",:"))
            except (ValueError, IndexError):
                row["lost"] = -1
    return out
