"""The validation table of docs/validation.md: variants of the indentation study against the paper.

Each variant is a study output directory (holding rate_<r>/, as demos/indentation_study.py writes
it); the table has one row per variant and rate, with the quantities of the paper's findings
(definitions: cartilage_fem.studies.indentation_report.comparison_table) and the paper's values.

    python benchmarks/validation_table.py "coarse, reference=benchmarks/measured/validation/coarse_reference" \
        "coarse, swollen=benchmarks/measured/validation/coarse_swollen" > table.md
"""

import argparse
import sys
from pathlib import Path

from cartilage_fem.studies.indentation_report import PAPER, comparison_table, find_rate_dirs

# (row key, heading, format); paper_<key> holds the paper's value where it gives one
QUANTITIES = (
    ("collagen_max_damage_pct", "max D_c (%)", "{:.0f}"),
    ("swelling_collagen_max_damage_pct", "max D_c after swelling (%)", "{:.1f}"),
    ("collagen_onset_compression_pct", "D_c > 0.01 onset (% compr.)", "{:.1f}"),
    ("collagen_onset_depth_pct", "D_c > 0.01 onset depth (% height)", "{:.0f}"),
    ("collagen_onset_10_compression_pct", "D_c > 0.1 onset (% compr.)", "{:.1f}"),
    ("collagen_onset_10_depth_pct", "D_c > 0.1 onset depth (% height)", "{:.0f}"),
    ("depth_of_max_collagen_damage_pct", "depth of max D_c at end (% height)", "{:.0f}"),
    ("collagen_damaged_volume_pct", "D_c > 0.01 volume under indenter (%)", "{:.0f}"),
    ("matrix_max_damage_pct", "max D_m (%)", "{:.0f}"),
    ("matrix_damaged_volume_pct", "D_m > 0.01 volume under indenter (%)", "{:.1f}"),
    ("matrix_damaged_volume_contact_pct", "D_m > 0.01 volume in contact zone (%)", "{:.1f}"),
    ("force_N", "force (N)", "{:.1f}"),
    ("steps", "steps", "{}"),
)


def cell(value, fmt: str) -> str:
    return "" if value is None or value == "" else fmt.format(value)


def table(variants: dict[str, Path]) -> str:
    head = ["variant", "rate (mm/min)", "run"] + [h for _, h, _ in QUANTITIES]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for label, out in variants.items():
        for row in comparison_table(find_rate_dirs(out)):
            values = [cell(row.get(key), fmt) for key, _, fmt in QUANTITIES]
            lines.append("| " + " | ".join([label, f"{row['rate_mm_min']:g}", row["status"], *values]) + " |")
    paper_rates = sorted({rate for key, _, _ in QUANTITIES for rate in PAPER.get(key, {})})
    for rate in paper_rates:
        values = [PAPER.get(key, {}).get(rate, "") for key, _, _ in QUANTITIES]
        lines.append("| " + " | ".join(["**paper**", f"{rate:g}", "", *values]) + " |")
    return "\n".join(lines) + "\n"


def variants_from(parser: argparse.ArgumentParser, items: list[str]) -> dict[str, Path]:
    """LABEL=DIR arguments as {label: directory}; a parser error for one without rate_<r> directories."""
    variants = {}
    for item in items:
        label, sep, path = item.partition("=")
        if not sep or not find_rate_dirs(path):
            parser.error(f"{item!r}: expected LABEL=DIR with rate_<r> directories in DIR")
        variants[label] = Path(path)
    return variants


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+", metavar="LABEL=DIR", help="a study output directory and its label")
    args = parser.parse_args(argv)
    sys.stdout.write(table(variants_from(parser, args.variants)))


if __name__ == "__main__":
    main()
