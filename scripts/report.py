#!/usr/bin/env python3
"""Markdown tables from `lipvol bench --json` records (standard library only).

    python3 scripts/report.py table1  docs/bench/paper-512.json   # Table 1 side by side
    python3 scripts/report.py timing  docs/bench/paper-512.json   # every method vs march/macrocell
    python3 scripts/report.py targets docs/bench/targets-1024.json  # issue 5's targets, met or not
    python3 scripts/report.py march_percent docs/bench/paper-512.json
    python3 scripts/report.py fill docs/REPRODUCTION.template.md docs/bench/paper-512.json

Every number comes from the records; nothing is typed in by hand except the paper's own
Table 1 values (NOTES.md section 7).
"""

import json
import sys
from collections import OrderedDict

# Stander & Hart 1994, Table 1: average step size in cells (hit rays, miss rays).
PAPER_TABLE1 = OrderedDict(
    [
        ("lobster", (1.52, 2.36)),
        ("sphere32", (2.95, 2.38)),
        ("sphere64", (4.10, 4.40)),
        ("sphere128", (5.20, 7.33)),
        ("sphere200", (6.36, 10.22)),
    ]
)

# Volumes on which issue 5 sets its targets, in the order of the issue.
TARGET_VOLUMES = ["sphere200", "lobster", "embryo", "headsq", "stent", "blobs256", "blobs512"]


def load(path):
    with open(path) as f:
        return json.load(f)


def group(records):
    """(volume, iso, view) -> {method: record}; an exact method's record without frame
    culling (`bench --culling both|off`) is keyed "METHOD nocull", as the bench prints it."""
    out = OrderedDict()
    for r in records:
        name = r["method"] + (" nocull" if r.get("exact") and r.get("culling") is False else "")
        out.setdefault((r["volume"], r["iso"], r["view"]), OrderedDict())[name] = r
    return out


def fmt(x, digits=2):
    return f"{x:.{digits}f}"


def iso_text(iso):
    return f"{iso:g}"


def table1(records):
    by_volume = OrderedDict()
    for (vol, iso, view), methods in group(records).items():
        if view == 0 and vol in PAPER_TABLE1 and vol not in by_volume:
            by_volume[vol] = (iso, methods)
    lines = [
        "| volume | iso | paper hit | `lipschitz` hit | ratio | paper miss | `lipschitz` miss | ratio | `lipschitz+` hit | `lipschitz+` miss |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for vol, (paper_hit, paper_miss) in PAPER_TABLE1.items():
        if vol not in by_volume:
            continue
        iso, m = by_volume[vol]
        lip, plus = m.get("lipschitz"), m.get("lipschitz+")
        if lip is None:
            continue
        row = [
            vol,
            iso_text(iso),
            fmt(paper_hit),
            fmt(lip["avg_step_hit"]),
            fmt(lip["avg_step_hit"] / paper_hit),
            fmt(paper_miss),
            fmt(lip["avg_step_miss"]),
            fmt(lip["avg_step_miss"] / paper_miss),
            fmt(plus["avg_step_hit"]) if plus else "",
            fmt(plus["avg_step_miss"]) if plus else "",
        ]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def timing(records):
    lines = []
    for (vol, iso, view), m in group(records).items():
        if view != 0:
            continue
        march = m.get("march", {}).get("render_ms")
        macro = m.get("macrocell", {}).get("render_ms")
        r0 = next(iter(m.values()))
        lines.append(
            f"\n**{vol}** ({'x'.join(map(str, r0['dims']))} {r0['dtype']}), iso {iso_text(iso)}, "
            f"{r0['width']}x{r0['height']}, {r0['threads']} threads\n"
        )
        lines.append(
            "| method | exact | render ms | / march | / macrocell | samples/ray hit | samples/ray miss | avg step hit | avg step miss | build once ms | build per iso ms | first image ms | pixels != dda |"
        )
        lines.append("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for name, r in m.items():
            row = [
                f"`{name}`",
                "yes" if r["exact"] else "no",
                fmt(r["render_ms"], 1),
                fmt(r["render_ms"] / march) if march else "",
                fmt(r["render_ms"] / macro) if macro else "",
                fmt(r["samples_per_ray_hit"]),
                fmt(r["samples_per_ray_miss"]),
                fmt(r["avg_step_hit"]),
                fmt(r["avg_step_miss"]),
                fmt(r["build_once_ms"], 1),
                fmt(r["build_per_iso_ms"], 1),
                fmt(r["first_image_ms"], 1),
                str(r["pixels_differing_from_dda"]),
            ]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def targets(records):
    checks = [
        ("minmax", 0.8, "render"),
        ("lipschitz", 0.5, "render"),
        ("march", 0.1, "render"),
        ("macrocell", 0.5, "render"),
        ("distance", 1.2, "render"),
        ("distance", 1.0, "render+rebuild"),
    ]
    head = ["volume", "iso"] + [
        f"vs `{m}` {'(+rebuild) ' if kind != 'render' else ''}(target <= {t:g})" for m, t, kind in checks
    ] + ["pixels != dda"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    met_all = True
    for (vol, iso, view), m in group(records).items():
        if view != 0 or vol not in TARGET_VOLUMES or "lipschitz+" not in m:
            continue
        plus = m["lipschitz+"]
        row = [vol, iso_text(iso)]
        for other, limit, kind in checks:
            o = m.get(other)
            if o is None:
                row.append("")
                continue
            if kind == "render":
                ratio = plus["render_ms"] / o["render_ms"]
                ok = ratio <= limit
            else:
                # lipschitz+ (no rebuild) against distance's rebuild plus render.
                ratio = plus["render_ms"] / (o["render_ms"] + o["build_per_iso_ms"])
                ok = ratio < limit
            met_all &= ok
            row.append(f"{ratio:.2f} {'met' if ok else '**not met**'}")
        diff = plus["pixels_differing_from_dda"]
        met_all &= diff == 0
        row.append(f"{diff} {'met' if diff == 0 else '**not met**'}")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def march_percent(records):
    """Render time of each method as a percentage of `march`'s, per volume and threshold."""
    methods = ["levoy", "minmax", "distance", "lipschitz", "lipschitz+", "macrocell"]
    lines = [
        "| volume, iso | " + " | ".join(f"`{m}`" for m in methods) + " |",
        "| --- |" + " ---: |" * len(methods),
    ]
    for (vol, iso, view), m in group(records).items():
        if view != 0 or "march" not in m:
            continue
        march = m["march"]["render_ms"]
        cells = [f"{100 * m[k]['render_ms'] / march:.0f}%" if k in m else "" for k in methods]
        lines.append(f"| {vol}, {iso_text(iso)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def fill(template_path, records):
    """The template with every {{name}} replaced by that table."""
    text = open(template_path).read()
    for name, f in TABLES.items():
        text = text.replace("{{" + name + "}}", f(records))
    return text


TABLES = {"table1": table1, "timing": timing, "targets": targets, "march_percent": march_percent}


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "fill":
        sys.stdout.write(fill(sys.argv[2], load(sys.argv[3])))
        return
    if len(sys.argv) != 3 or sys.argv[1] not in TABLES:
        sys.exit(__doc__)
    print(TABLES[sys.argv[1]](load(sys.argv[2])))


if __name__ == "__main__":
    main()
