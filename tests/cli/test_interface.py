#!/usr/bin/env python3
"""The common interface of every tool (issue 16), as a new user meets it:

- `--help` shows the defaults the tool uses: every `--name TYPE=DEFAULT` of the help equals the
  value `--print-config` prints for that key (typed: numbers as numbers, switches as booleans);
- `--print-config` alone works (no input, no -o), prints only the algorithm's parameters (not
  the files, --format, --report, -q/-v), and is a valid --config: fed back, it prints the same;
  with a bad value it exits 2 and names the parameter;
- booleans: every one a switch with a --no- form (--name, --no-name, --name=false, and the
  config's true/false), seen through --print-config;
- -q silences progress, not warnings or errors: a run refused under -q says why on stderr, a run
  with warnings under --strict -q exits 5 and prints them; -v adds detail;
- a failed run writes its --report with the error; reports state the units and z convention;
- gm-quality takes -o; gm-convert counts the tets of a volume mesh;
- a region has one number (and name) in the .inp, .vtu, .msh and gm-quality's report;
- configs/*.json are the tools' defaults (`--print-config`).

Run by CTest with Debian's /usr/bin/python3 (numpy)."""
import json
import os
import re

import numpy as np

from harness import Harness

H = Harness("interface")
run, check, path = H.run, H.check, H.path

TOOLS = ["gm-convert", "gm-quality", "gm-extend", "gm-extract", "gm-triangulate", "gm-intersect",
         "gm-remesh", "gm-tet", "gm-view"]
NOT_PARAMETERS = {"output", "format", "report", "quiet", "verbose", "config", "print_config", "help",
                  "version", "input"}
# A value each tool must refuse, and the word its message must hold.
BAD = {"gm-quality": (["--spacing", "-1"], "spacing"), "gm-extend": (["--tolerance", "-1"], "tolerance"),
       "gm-extract": (["--min-cells", "-1"], "min_cells"),
       "gm-triangulate": (["--max-edge", "-1"], "max_edge"),
       "gm-intersect": (["--box", "1,2,3"], "box"), "gm-remesh": (["--spacing", "-5"], "spacing"),
       "gm-tet": (["--engine", "foo"], "engine"), "gm-view": (["--size", "10,10"], "size")}


def print_config(tool, *argv):
    rc, out, err = run(tool, "--print-config", *argv)
    try:
        return rc, json.loads(out), err
    except ValueError:
        return rc, None, err


def help_defaults(tool):
    """{key: (type, default)} from `--help`: `--name TYPE=DEFAULT` and `--name,--no-name{false}=D`."""
    rc, out, _ = run(tool, "--help")
    found = {}
    for line in out.decode().splitlines():
        m = re.match(r"\s+(?:-\w,)?--([a-z0-9-]+)(,--no-[a-z0-9-]+\{false\})?(?: ([A-Z]+))?=(\S+)", line)
        if m:
            key = m.group(1).replace("-", "_")
            found[key] = ("SWITCH" if m.group(2) else m.group(3), m.group(4))
    return found


def same(kind, text, value):
    if kind == "SWITCH":
        return value is (text == "true")
    if kind in ("FLOAT", "INT", "UINT"):
        return isinstance(value, (int, float)) and not isinstance(value, bool) and \
            np.isclose(float(text), float(value))
    return value == text


def print_config_checks():
    for tool in TOOLS:
        rc, cfg, err = print_config(tool)
        check(f"{tool} --print-config alone: exit 0, JSON", rc == 0 and isinstance(cfg, dict), (rc, err[-200:]))
        if not isinstance(cfg, dict):
            continue
        extra = NOT_PARAMETERS & set(cfg)
        check(f"{tool} --print-config: the parameters only", not extra, extra)
        strings = [k for k, v in cfg.items() if isinstance(v, str) and re.fullmatch(r"-?[0-9.]+(e-?[0-9]+)?", v)]
        check(f"{tool} --print-config: numbers as numbers", not strings, strings)
        defaults = help_defaults(tool)
        wrong = {k: (t, d, cfg.get(k)) for k, (t, d) in defaults.items()
                 if k in cfg and not same(t, d, cfg[k])}
        shown = [k for k in defaults if k in cfg]
        check(f"{tool} --help defaults are the ones used ({len(shown)} compared)", shown and not wrong, wrong)
        # A valid --config: fed back it prints the same (tools whose defaults need a value added).
        need = {"gm-extend": ["--tolerance", "10"], "gm-remesh": ["--spacing", "100"]}.get(tool, [])
        rc, cfg1, _ = print_config(tool, *need)
        cfile = path(f"{tool}.json")
        with open(cfile, "w") as f:
            json.dump(cfg1, f)
        rc2, cfg2, err2 = print_config(tool, "--config", cfile)
        check(f"{tool} --print-config output is a --config that prints the same", rc2 == 0 and cfg2 == cfg1,
              (rc2, err2[-200:]))
        if tool in BAD:
            argv, word = BAD[tool]
            rc, bad, err = print_config(tool, *argv)
            check(f"{tool} --print-config {' '.join(argv)}: exit 2, the parameter named",
                  rc == 2 and word in err.replace("-", "_") and bad is None, (rc, err[-200:]))
        # Every boolean: --name, --no-name, --name=false, config true/false.
        for key, value in cfg.items():
            if not isinstance(value, bool):
                continue
            flag = key.replace("_", "-")
            on = print_config(tool, *need, f"--{flag}")[1] or {}
            off = print_config(tool, *need, f"--no-{flag}")[1] or {}
            eq = print_config(tool, *need, f"--{flag}=false")[1] or {}
            cf = path(f"{tool}_{key}.json")
            with open(cf, "w") as f:
                json.dump({key: not value}, f)
            conf = print_config(tool, *need, "--config", cf)[1] or {}
            check(f"{tool} --{flag} / --no-{flag} / --{flag}=false / config",
                  on.get(key) is True and off.get(key) is False and eq.get(key) is False and
                  conf.get(key) is (not value), (on.get(key), off.get(key), eq.get(key), conf.get(key)))


def configs_are_defaults():
    for name in ("intersect", "remesh", "tet", "view"):
        want = json.load(open(os.path.join(H.args.source, "configs", name + ".json")))
        rc, cfg, _ = print_config("gm-" + name)
        check(f"configs/{name}.json = gm-{name} --print-config", cfg == want,
              {k: (want.get(k), cfg.get(k)) for k in set(want) | set(cfg or {}) if want.get(k) != (cfg or {}).get(k)})


def horizon(name, z):
    """A flat 3 x 3 grid horizon over the unit box (TSurf)."""
    lines = ["GOCAD TSurf 1", "HEADER {", f"name: {name}", "}", "TFACE"]
    xs = [-0.1, 0.5, 1.1]
    for j, y in enumerate(xs):
        for i, x in enumerate(xs):
            lines.append("VRTX %d %.3f %.3f %.3f" % (3 * j + i + 1, x, y, z))
    for j in range(2):
        for i in range(2):
            a = 3 * j + i + 1
            lines += ["TRGL %d %d %d" % (a, a + 1, a + 4), "TRGL %d %d %d" % (a, a + 4, a + 3)]
    p = path(name + ".ts")
    with open(p, "w") as f:
        f.write("\n".join(lines + ["END"]) + "\n")
    return p


def verbosity():
    h = horizon("h", 0.43)
    # An error under -q: said on stderr, exit 3, nothing written.
    out, rep = path("none.inp"), path("none.json")
    rc, _, err = run("gm-remesh", path("missing.ts"), "--spacing", "1", "-o", out, "-q", "--report", rep)
    check("-q on an error: exit 3, the error on stderr", rc == 3 and "missing.ts" in err, (rc, err))
    r = json.load(open(rep)) if os.path.exists(rep) else {}
    check("a failed run still writes its --report, with the error and the exit code, not the output",
          "missing.ts" in r.get("error", "") and r.get("exit_code") == 3 and not os.path.exists(out), r)
    # Warnings under --strict -q: exit 5 and the warning on stderr.
    rc, _, err = run("gm-intersect", h, "-o", path("open.inp"), "--strict", "-q")
    check("--strict -q with warnings: exit 5, the warning on stderr", rc == 5 and "warning" in err, (rc, err))
    # Progress by default, none under -q, detail under -v.
    box = "0,0,0,1,1,1"
    model = path("m.inp")
    rc, _, err_default = run("gm-intersect", h, "--box", box, "--spacing", "0.25", "-o", model, "--report",
                             path("m_report.json"))
    rc_q, _, err_q = run("gm-intersect", h, "--box", box, "--spacing", "0.25", "-o", path("mq.inp"), "-q")
    rc_v, _, err_v = run("gm-intersect", h, "--box", box, "--spacing", "0.25", "-o", path("mv.inp"), "-v")
    check("gm-intersect: progress by default, nothing under -q, more under -v",
          rc == rc_q == rc_v == 0 and "inserted" in err_default and err_q.strip() == "" and
          len(err_v) > len(err_default), (err_default, err_q, err_v))
    for tool, argv in (("gm-remesh", [model, "--spacing", "0.25", "-o", path("r.inp")]),
                       ("gm-convert", [model, "-o", path("c.obj")]),
                       ("gm-quality", [model])):
        rc, _, e0 = run(tool, *argv)
        rc1, _, e1 = run(tool, *argv, "-v")
        check(f"{tool} -v adds detail", rc == rc1 == 0 and len(e1) > len(e0), (e0[-200:], e1[-200:]))
    # gm-quality -o; gm-convert counts tets.
    q = path("q.json")
    rc, out, err = run("gm-quality", model, "-o", q)
    check("gm-quality -o writes the report there (not stdout)",
          rc == 0 and os.path.exists(q) and "overall" in json.load(open(q)) and out.strip() == b"", (rc, err))
    tet, trep = path("t.inp"), path("t.json")
    rc, _, err = run("gm-tet", model, "-o", tet, "-q", "--report", trep)
    check("gm-tet on the box", rc == 0, err[-300:])
    units = [json.load(open(trep)).get("units", {}) if rc == 0 else {},
             json.load(open(q)).get("units", {}), json.load(open(path("m_report.json"))).get("units", {})]
    check("the reports state the units and the z convention (gm-tet, gm-quality, gm-intersect)",
          all(u.get("length") == "m" and "elevation" in u.get("z", "") and u.get("volume") == "m3" for u in units),
          units)
    if rc == 0:
        rc, _, err = run("gm-convert", tet, "-o", path("t.vtu"))
        m = re.search(r"(\d+) tets", err)
        check("gm-convert counts the tets it writes", rc == 0 and m and int(m.group(1)) > 0, err)
        region_numbering(tet, model)


def region_numbering(tet, model):
    """One number per region in the surface model (gm-quality's region_list), the tet mesh's
    .inp, the .vtu (cell array `region`), the .msh (physical groups of dimension 3) and
    gm-quality's report of the tets, with the same names."""
    import meshio
    inp_ids = {}
    for line in open(tet):
        m = re.match(r"\*\* geomesh region id=(-?\d+) set=\S+ name=(\S+)", line)
        if m:
            inp_ids[int(m.group(1))] = m.group(2)
    rc, _, err = run("gm-convert", tet, "-o", path("r.vtu"))
    rc2, _, err2 = run("gm-convert", tet, "-o", path("r.msh"))
    rc3, q, err3 = run("gm-quality", tet, "--no-self-intersections")
    if not check("region numbering: the tet mesh converts and measures", rc == rc2 == rc3 == 0,
                 (err, err2, err3)):
        return
    v = meshio.read(path("r.vtu"))
    vtu = set()
    for block, data in zip(v.cells, v.cell_data.get("region", [])):
        if block.type == "tetra":
            vtu |= set(int(x) for x in data)
    msh = meshio.read(path("r.msh"))
    msh_ids = {int(tag): name for name, (tag, dim) in msh.field_data.items() if int(dim) == 3}
    report = {r["id"]: r["name"] for r in json.loads(q)["volume"]["regions"]}
    rc, qs, _ = run("gm-quality", model, "--no-self-intersections")
    surface = {r["id"]: r["name"] for r in json.loads(qs).get("region_list", []) if not r["universe"]}
    check("region numbering: the same ids and names in the surface model, .inp, .vtu, .msh and gm-quality",
          inp_ids and set(inp_ids) == vtu == set(msh_ids) == set(report) and
          inp_ids == msh_ids == report == surface and min(inp_ids) >= 1, (surface, inp_ids, vtu, msh_ids, report))


print_config_checks()
configs_are_defaults()
verbosity()
H.finish()
