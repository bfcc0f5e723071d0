#!/usr/bin/python3
"""docs/results.json and docs/results.md from the evaluations of scripts/reproduce.sh.

  results.py --extract STEP_DIR DATAROOT OUT_JSON  one finished evaluation (an `occloop run`
                                             or `occloop openloop` folder) as the small file
                                             the tables are made from
  results.py STORE RESULTS_JSON RESULTS_MD   tables of every extract under STORE
                                             (docs/results: closed/NAME.json, open/NAME.json),
                                             what has none named pending
  results.py --check CHECK_DIR RESULTS_JSON  the planners without a model, recomputed
                                             in CHECK_DIR/<planner>, against the file

The extracts are committed: a finished evaluation is never run again and its
numbers survive the run folders (which are not). Every number comes from an
occloop output (summary.json of `occloop run`, tables.json and samples.jsonl
of `occloop openloop`); this script only gathers them, ranks them and draws
them. The one metric it computes itself is the per-sample L2 at 3 s
(||p_6 - p*_6||, docs/metrics.md `l2_at_m_3s`), for the bootstrap of the rank
correlation; it checks that its mean equals the one occloop reported.
"""
import json
import math
import os
import sys

import numpy as np

# The paper's figures (ICLR 2025, PreWorld), beside which each table stands.
PAPER = {
    "table5_miou": {"150 scenes": {"scratch": 18.66, "pretrained": 25.02}, "450 scenes": {"scratch": 31.99, "pretrained": 33.37},
                    "700 scenes": {"scratch": 33.95, "pretrained": 34.69}},
    "table4_miou": {"none": 33.95, "rgb": 34.11, "rgb+depth": 34.43, "rgb+depth+semantic": 34.69},
    "table6_forecast_miou": {  # 1 s, 2 s, 3 s, avg
        "Copy&Paste": [9.76, 7.37, 6.23, 7.79], "no ego, no SSP, no TS": [11.12, 7.73, 5.89, 8.25],
        "ego": [11.17, 8.54, 6.83, 8.85], "ego + TS": [11.69, 8.72, 6.77, 9.06], "ego + SSP": [11.58, 9.14, 7.34, 9.35],
        "ego + SSP + TS": [12.27, 9.24, 7.15, 9.55]},
}
SUITE = "scenarios/suites/default-3seeds.yaml"
HELD_OUT = "data/default (the default suite's export, 24 scenes, 1,419 keyframes)"
BOOT_RESAMPLES, BOOT_SEED = 2000, 20240601

CLOSED_ROWS = [  # folder under REPRO/closed, label
    ("model-shipped-nogate", "PreWorld-small (shipped) raw (--no-gate)"),
    ("model-shipped", "PreWorld-small (shipped) + gate"),
    ("model-shipped-oracle-occupancy", "PreWorld-small (shipped) + gate on ground-truth occupancy"),
    ("model-epoch1", "PreWorld-small epoch 1 (no trajectory prior, margin 3) + gate"),
    ("model-epoch1-projected", "PreWorld-small epoch 1 re-timed onto the kinematic limits + gate"),
    ("model-cvprior", "PreWorld-small epoch 1, trajectory over constant velocity (cvprior, margin 3) + gate"),
    ("idm", "idm"), ("idm+gate", "idm + gate"),
    ("constant-velocity", "constant-velocity"), ("constant-velocity+gate", "constant-velocity + gate"),
    ("expert", "expert (SUMO)"),
]
CHECKED = ["idm", "idm+gate", "constant-velocity", "constant-velocity+gate", "expert"]
CLOSED_METRICS = ["collision_rate", "at_fault_collisions_per_100km", "route_completion", "driving_score",
                  "gate_rejection_rate", "fallback_success_rate", "progress_m"]
# E1-E3: name of the trained variant under REPRO/open. RECIPE is small's first fine-tuning epoch, the recipe
# every variant changes one thing of (the shipped model is it with its trajectory over constant velocity).
RECIPE = "epoch1"
TABLE5 = [("20 %", "ft-scratch-20pct-s0", "ft-pre-20pct-s0"), ("20 % (seed 1)", "ft-scratch-20pct-s1", "ft-pre-20pct-s1"),
          ("50 %", "ft-scratch-50pct-s0", "ft-pre-50pct-s0"), ("100 %", "ft-scratch-100pct-s0", RECIPE)]
TABLE4 = [("rgb", "ft-ptrgb-20pct-s0"), ("rgb+depth", "ft-ptrgbd-20pct-s0"), ("rgb+depth+semantic", "ft-pre-20pct-s0"),
          ("none (from scratch)", "ft-scratch-20pct-s0")]
TABLE6 = [("without ego state", "noego"), ("without trajectory supervision", "ft-notraj-100pct-s0"),
          ("without pre-training", "ft-scratch-100pct-s0"), ("ego + SSP + TS (epoch 1)", RECIPE),
          ("ego + SSP + TS, 4 epochs (all six forecast steps supervised)", "finetune-4ep")]
# Table 6's leave-one-out rows: (what is left out, variant), from the "without ..." rows.
LEAVE_ONE_OUT = [(label[len("without "):], name) for label, name in TABLE6 if label.startswith("without ")]


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        return None
    except json.JSONDecodeError as e:
        sys.exit(f"results: {path}: not valid JSON ({e})")


def read_step(store, step):
    """The extract of one evaluation step (closed/NAME or open/NAME), None while it is pending."""
    return read_json(os.path.join(store, step + ".json"))


def closed_summary(store, name):
    e = read_step(store, "closed/" + name)
    return e["summary"] if e else None


def open_tables(store, name):
    e = read_step(store, "open/" + name)
    return e["tables"] if e else None


def write_json(path, obj):
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, path)


def extract(step_dir, dataroot, out_path):
    """The part of a finished run folder the tables need: a closed-loop summary and each run's driving
    score, or the open-loop tables and each sample's scene and L2 at 3 s (model, constant velocity)."""
    summary = read_json(os.path.join(step_dir, "summary.json"))
    if summary is not None:
        scores = {}
        runs = os.path.join(step_dir, "scenarios")
        for run in sorted(os.listdir(runs)):
            r = read_json(os.path.join(runs, run, "result.json"))
            if r and r["status"] == "ok":
                scores.setdefault(r["scenario"], []).append(r["metrics"]["driving_score"])
        keep = {k: summary[k] for k in ("format", "suite", "runs_ok", "runs_failed", "metrics") if k in summary}
        write_json(out_path, {"kind": "closed", "summary": keep, "driving_score_by_scenario": scores})
        return 0
    tables = read_json(os.path.join(step_dir, "tables.json"))
    if tables is None:
        sys.exit(f"results --extract: {step_dir}: neither summary.json (occloop run) nor tables.json (occloop openloop)")
    samples = os.path.join(step_dir, "samples.jsonl")
    per_sample = {}
    if "table3_planning" in tables and os.path.exists(samples):
        scene = scene_of_samples(dataroot)
        for key, table in (("planning", "table3_planning"), ("planning_constant_velocity", "table3_planning_constant_velocity")):
            if table not in tables:
                continue
            l2 = l2_3s(samples, key)
            mean = float(np.mean(list(l2.values()))) if l2 else float("nan")
            if abs(mean - tables[table]["l2_at_m_3s"]) > 1e-4:
                sys.exit(f"results --extract: {samples}: per-sample L2 at 3 s averages {mean:.6f}, "
                         f"occloop reported {tables[table]['l2_at_m_3s']:.6f}")
            for token, v in l2.items():
                per_sample.setdefault(token, {"scene": scene.get(token, "")})[key] = round(v, 6)
    write_json(out_path, {"kind": "open", "tables": tables, "l2_3s": per_sample})
    return 0


def metric_row(summary):
    m = summary["metrics"]
    return {k: {"mean": m[k]["mean"], "ci": [m[k]["ci_low"], m[k]["ci_high"]], "n": m[k]["n"]} for k in CLOSED_METRICS if k in m}


def closed_loop(store):
    rows = []
    for name, label in CLOSED_ROWS:
        s = closed_summary(store, name)
        rows.append({"run": name, "label": label, "metrics": metric_row(s) if s else None,
                     "runs_ok": s["runs_ok"] if s else None})
    return rows


def occupancy(tables):
    t1, fc = tables["table1_occupancy"], tables["table2_forecast"]
    model = next(r for r in fc if not r["model"].startswith("copy-paste"))
    cp = next((r for r in fc if r["model"].startswith("copy-paste")), None)
    pick = lambda r: [r["miou_1s_pct"], r["miou_2s_pct"], r["miou_3s_pct"], r["miou_avg_pct"]]
    return {"miou": t1["miou_pct"], "iou": t1["iou_pct"], "rayiou": tables["rayiou"]["rayiou_pct"],
            "forecast_miou": pick(model), "copy_paste_forecast_miou": pick(cp) if cp else None,
            "l2_stp3_avg": tables["table3_planning"]["l2_stp3_m_avg"],
            "collision_stp3_avg": tables["table3_planning"]["collision_stp3_pct_avg"]}


def ceiling(store):
    t = open_tables(store, "ceiling")
    return {"miou": t["table1_occupancy"]["miou_pct"], "iou": t["table1_occupancy"]["iou_pct"]} if t else None


def variants(store, names):
    out = {}
    for n in names:
        t = open_tables(store, n)
        out[n] = occupancy(t) if t else None
    return out


# --- E5: open loop against closed loop ------------------------------------------
def scene_of_samples(dataroot):
    samples = read_json(os.path.join(dataroot, "v1.0-default", "sample.json")) or []
    scenes = {s["token"]: s["name"] for s in read_json(os.path.join(dataroot, "v1.0-default", "scene.json")) or []}
    return {s["token"]: scenes[s["scene_token"]] for s in samples}


def l2_3s(samples_path, key):
    """Per sample token, ||pred_6 - gt_6|| of the planning entry `key` (model or constant velocity)."""
    out = {}
    with open(samples_path) as f:
        for line in f:
            s = json.loads(line)
            p = s.get("planning")
            if not isinstance(p, dict) or len(p.get("gt", [])) < 6:
                continue
            pred = p["pred"] if key == "planning" else s.get(key)
            if not pred or len(pred) < 6:
                continue
            out[s["token"]] = math.hypot(pred[5][0] - p["gt"][5][0], pred[5][1] - p["gt"][5][1])
    return out


def ranks(x):
    order = np.argsort(x, kind="stable")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    for v in np.unique(x):  # ties share their mean rank
        r[x == v] = r[x == v].mean()
    return r


def spearman(a, b):
    ra, rb = ranks(np.asarray(a, float)), ranks(np.asarray(b, float))
    if ra.std() == 0 or rb.std() == 0:
        return float("nan")
    return float(np.corrcoef(ra, rb)[0, 1])


def open_vs_closed(store):
    entries = []  # name, open extract, planning key, table, closed extract
    odir = os.path.join(store, "open")
    names = sorted(f[:-5] for f in os.listdir(odir) if f.endswith(".json")) if os.path.isdir(odir) else []
    for name in names:
        if name == "ceiling" or read_step(store, "closed/model-" + name) is None:
            continue
        entries.append((name, "open/" + name, "planning", "table3_planning", "closed/model-" + name))
    if entries and read_step(store, "closed/constant-velocity") is not None:
        entries.append(("constant-velocity", entries[0][1], "planning_constant_velocity", "table3_planning_constant_velocity",
                        "closed/constant-velocity"))
    if len(entries) < 3:
        return None
    rows, per_token, per_run, scene = [], [], [], {}
    for name, ostep, key, table, cstep in entries:
        o, c = read_step(store, ostep), read_step(store, cstep)
        tables = o["tables"]
        l2 = {t: v[key] for t, v in o["l2_3s"].items() if key in v}
        scene.update({t: v["scene"] for t, v in o["l2_3s"].items()})
        rows.append({"name": name, "l2_at_m_3s": tables[table]["l2_at_m_3s"],
                     "collision_stp3_pct_avg": tables[table]["collision_stp3_pct_avg"],
                     "driving_score": c["summary"]["metrics"]["driving_score"]["mean"]})
        per_token.append(l2)
        per_run.append(c["driving_score_by_scenario"])
    common = sorted(set.intersection(*(set(t) for t in per_token)))
    scenarios = sorted(set.intersection(*(set(r) for r in per_run)))
    by_scenario = {sc: [t for t in common if scene.get(t, "").rsplit("-s", 1)[0] == sc] for sc in scenarios}
    def stats(pick):
        l2 = [np.mean([per_token[e][t] for sc in pick for t in by_scenario[sc]]) for e in range(len(rows))]
        ds = [np.mean([v for sc in pick for v in per_run[e][sc]]) for e in range(len(rows))]
        return -np.asarray(l2), np.asarray(ds)  # lower L2 is better: rank -L2
    neg_l2, ds = stats(scenarios)
    rho = spearman(neg_l2, ds)
    rng = np.random.default_rng(BOOT_SEED)
    boot = []
    for _ in range(BOOT_RESAMPLES):
        pick = list(rng.choice(scenarios, size=len(scenarios), replace=True))
        if not any(by_scenario[sc] for sc in pick):
            continue
        r = spearman(*stats(pick))
        if not math.isnan(r):
            boot.append(r)
    rho_col = spearman(-np.asarray([r["collision_stp3_pct_avg"] for r in rows]), np.asarray([r["driving_score"] for r in rows]))
    return {"entries": rows, "samples": len(common), "scenarios": len(scenarios),
            "spearman_l2_3s_vs_driving_score": rho,
            "spearman_ci": [float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))] if boot else None,
            "spearman_collision_vs_driving_score": rho_col}


# --- output ----------------------------------------------------------------------
def fmt(v, digits=3):
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def ci_cell(m, key, digits=3):
    if not m or key not in m or m[key]["mean"] is None:
        return "—"  # no run defines it (a gate rejection rate without a gate)
    c = m[key]
    return f"{c['mean']:.{digits}f} [{c['ci'][0]:.{digits}f}, {c['ci'][1]:.{digits}f}]"


def svg_bars(path, title, labels, values, unit):
    """A horizontal bar chart (hand-written SVG: no plotting library on the machines this runs on)."""
    w, row, left = 640, 22, 300
    vmax = max([v for v in values if v is not None] + [1e-9])
    h = 40 + row * len(labels)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
             f'<text x="8" y="18" font-weight="bold">{title}</text>']
    for i, (lab, v) in enumerate(zip(labels, values)):
        y = 30 + i * row
        parts.append(f'<text x="{left - 6}" y="{y + 14}" text-anchor="end">{lab}</text>')
        if v is not None:
            bw = (w - left - 70) * v / vmax
            parts.append(f'<rect x="{left}" y="{y + 3}" width="{bw:.1f}" height="{row - 6}" fill="#4878a8"/>')
            parts.append(f'<text x="{left + bw + 4:.1f}" y="{y + 14}">{v:.3f} {unit}</text>')
    parts.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(parts) + "\n")


def seed_pairs(t5):
    """The (from scratch, pre-trained) Table 5 entries of every 20 % seed; [] until at least two seeds have both."""
    pairs = [(t5.get(a), t5.get(b)) for label, a, b in TABLE5 if label.startswith("20 %")]
    return pairs if len(pairs) >= 2 and all(a and b for a, b in pairs) else []


def pending_names(results):
    names = [r["run"] for r in results["closed_loop"] if r["metrics"] is None]
    for table in ("table5", "table4", "table6"):
        names += [n for n, v in results[table].items() if v is None]
    return sorted(set(names))


def seed_spread(t5):
    """The smaller of the two arms' seed-to-seed mIoU ranges over seed_pairs() (from scratch, pre-trained); None
    while seed_pairs() is empty."""
    seeds = seed_pairs(t5)
    if not seeds:
        return None
    return min(max(v[i]["miou"] for v in seeds) - min(v[i]["miou"] for v in seeds) for i in (0, 1))


def findings(results):
    """The headline statements, each computed from the tables below (none where its inputs are pending)."""
    out = []
    cl = {r["run"]: r["metrics"] for r in results["closed_loop"]}
    raw, gated, oracle = cl.get("model-shipped-nogate"), cl.get("model-shipped"), cl.get("model-shipped-oracle-occupancy")
    mean = lambda m, k: m[k]["mean"]
    if raw and gated:
        per_km_falls = mean(gated, "at_fault_collisions_per_100km") < mean(raw, "at_fault_collisions_per_100km")
        out.append(f"- **What the gate saves for PreWorld-small.** Raw, the model completes "
                   f"{mean(raw, 'route_completion'):.0%} of its routes and collides in {mean(raw, 'collision_rate'):.0%} of the "
                   f"runs; behind the gate it collides in {mean(gated, 'collision_rate'):.0%} and completes "
                   f"{mean(gated, 'route_completion'):.0%}, rejecting {mean(gated, 'gate_rejection_rate'):.0%} of its "
                   f"decisions: driving score {mean(raw, 'driving_score'):.3f} raw, {mean(gated, 'driving_score'):.3f} gated. "
                   f"Per 100 km driven, at-fault collisions {'fall' if per_km_falls else 'rise'} "
                   f"({mean(raw, 'at_fault_collisions_per_100km'):.0f} -> {mean(gated, 'at_fault_collisions_per_100km'):.0f})"
                   + ("" if per_km_falls else ": the gate avoids collisions by not driving, not by steering clear") + ".")
    if gated and oracle:
        more = mean(oracle, "gate_rejection_rate") >= mean(gated, "gate_rejection_rate")
        out.append(f"- **The gate on ground-truth occupancy** brings the collision rate to {mean(oracle, 'collision_rate'):.0%} "
                   f"(on the model's own occupancy {mean(gated, 'collision_rate'):.0%}) and rejects "
                   f"{mean(oracle, 'gate_rejection_rate'):.0%} of the decisions ({mean(gated, 'gate_rejection_rate'):.0%})"
                   + (": the model's occupancy lets collisions through, and its trajectories, not its occupancy, are what the "
                      "gate refuses." if more else "."))
    for row, base, headline in [
            ("model-epoch1-projected", "model-epoch1", "Re-timing epoch 1's trajectory onto the gate's kinematic "
                                                       "limits** (`gate.project_candidate`)"),
            ("model-cvprior", "model-epoch1", "Epoch 1's trajectory as a residual over constant velocity** (`cvprior`: "
                                              "the trajectory branch alone retrained, the occupancy epoch 1's)"),
            ("model-shipped", "model-cvprior", "The occupancy decision margin 3 -> 5** (cvprior -> the shipped model, "
                                               "the margin chosen on the validation suite)")]:
        m, b = cl.get(row), cl.get(base)
        if b and m:
            out.append(f"- **{headline} takes the rejections from {mean(b, 'gate_rejection_rate'):.0%} to "
                       f"{mean(m, 'gate_rejection_rate'):.0%} of the decisions; collision rate "
                       f"{mean(b, 'collision_rate'):.0%} -> {mean(m, 'collision_rate'):.0%}, route completion "
                       f"{mean(b, 'route_completion'):.0%} -> {mean(m, 'route_completion'):.0%}, driving score "
                       f"{mean(b, 'driving_score'):.3f} -> {mean(m, 'driving_score'):.3f}.")
    if cl.get("idm+gate") and gated:
        out.append(f"- idm behind the same gate scores {mean(cl['idm+gate'], 'driving_score'):.3f} (collision rate "
                   f"{mean(cl['idm+gate'], 'collision_rate'):.0%}) against PreWorld-small's {mean(gated, 'driving_score'):.3f}"
                   + (f"; the expert {mean(cl['expert'], 'driving_score'):.3f}." if cl.get("expert") else "."))
    e5 = results.get("open_vs_closed")
    if e5:
        best_open = min(e5["entries"], key=lambda e: e["l2_at_m_3s"])
        by_closed = sorted(e5["entries"], key=lambda e: -e["driving_score"])
        place = by_closed.index(best_open) + 1
        ci = e5["spearman_ci"]
        out.append(f"- **Open-loop L2 against closed-loop driving.** The entry with the lowest open-loop L2 at 3 s "
                   f"(`{best_open['name']}`, {best_open['l2_at_m_3s']:.2f} m) is number {place} of {len(by_closed)} by "
                   f"closed-loop driving score; Spearman's rho {e5['spearman_l2_3s_vs_driving_score']:.2f}"
                   + (f" (95 % interval {ci[0]:.2f} to {ci[1]:.2f})" if ci else "") + ".")
    t6 = results["table6"].get(RECIPE)
    if t6 and t6["copy_paste_forecast_miou"]:
        wins = [h for h, m, c in zip(("1 s", "2 s", "3 s"), t6["forecast_miou"], t6["copy_paste_forecast_miou"]) if m > c]
        out.append(f"- **Forecasting beats Copy&Paste {('only at ' + ', '.join(wins)) if wins and len(wins) < 3 else ('at every horizon' if wins else 'at no horizon')}** "
                   f"(the paper: at every horizon): epoch 1's forecast mIoU "
                   f"{' / '.join(f'{x:.2f}' for x in t6['forecast_miou'][:3])} against Copy&Paste "
                   f"{' / '.join(f'{x:.2f}' for x in t6['copy_paste_forecast_miou'][:3])} at 1 / 2 / 3 s, after one "
                   f"fine-tuning epoch that supervises forecasts up to 1 s.")
    t6_4 = results["table6"].get("finetune-4ep")
    if t6_4 and t6_4["copy_paste_forecast_miou"]:
        margins = [m - c for m, c in zip(t6_4["forecast_miou"][:3], t6_4["copy_paste_forecast_miou"][:3])]
        out.append(f"- After all four epochs of small's schedule (the curriculum's later epochs supervise five and six "
                   f"forecast steps) the forecast minus its own Copy&Paste is "
                   f"{' / '.join(f'{d:+.2f}' for d in margins)} mIoU at 1 / 2 / 3 s"
                   + (": with the full curriculum it forecasts, if barely beyond 1 s." if min(margins) > 0 else "."))
    t6_all = results["table6"].get(RECIPE)
    left_out = [(what, results["table6"][name]) for what, name in LEAVE_ONE_OUT if results["table6"].get(name)]
    if t6_all and left_out:
        full = t6_all["forecast_miou"][1:3]
        falls = all(b < a for _, v in left_out for a, b in zip(full, v["forecast_miou"][1:3]))
        line = (f"- **{'Each component carries the forecasts beyond 1 s' if falls and len(left_out) == len(LEAVE_ONE_OUT) else 'Forecasts beyond 1 s, component by component'}** (leave-one-out from epoch 1's recipe: 100 % of the scenes, one fine-tuning "
                f"epoch each, two forecast steps supervised): forecast mIoU at 2 / 3 s "
                f"{' / '.join(f'{x:.2f}' for x in full)} with all three, against "
                + "; ".join(f"{' / '.join(f'{x:.2f}' for x in v['forecast_miou'][1:3])} without {what}" for what, v in left_out))
        if falls:
            line += (". Without any one of them the forecasts beyond the supervised 1 s fall away, the paper's Table 6 "
                     "ordering (each component adds), by a wider margin than the paper's")
        notraj = dict(left_out).get("trajectory supervision")
        if notraj and notraj["miou"] > t6_all["miou"]:
            spread = seed_spread(results["table5"])
            line += (f". Without trajectory supervision the current occupancy scores higher ({notraj['miou']:.2f} "
                     f"against {t6_all['miou']:.2f} mIoU, one seed each"
                     + (f"; seeds at 20 % differ by up to {spread:.2f}" if spread is not None else "") + ")")
        out.append(line + ".")
    t5 = results["table5"]
    gains = [(label, t5[b]["miou"] - t5[a]["miou"]) for label, a, b in TABLE5 if t5.get(a) and t5.get(b)]
    if gains:
        line = ("- Pre-training adds " + ", ".join(f"{g:+.2f} mIoU at {label}" for label, g in gains) +
                " (the paper: +6.36 at 150 of 700 scenes, +0.74 at 700).")
        spread = seed_spread(t5)
        if spread is not None:
            largest = max(abs(g) for label, g in gains if label.startswith("20 %"))
            if spread > largest:
                line += (f" At 20 % the seed-to-seed spread of either arm (at least {spread:.2f} mIoU: other scenes, "
                         f"another order) is larger than the gain: at 20 % one pre-training epoch on simulated 2D "
                         f"labels does not measurably help the occupancy here.")
        out.append(line)
    pre = [(label, t5[b]["miou"]) for label, a, b in TABLE5 if t5.get(b) and "seed" not in label]
    if len(pre) >= 2:
        rising = all(y > x for (_, x), (_, y) in zip(pre, pre[1:]))
        out.append("- **Data scale** (pre-trained arm): mIoU " + " -> ".join(f"{v:.2f} at {label}" for label, v in pre) +
                   ("; more 3D labels help, as in the paper's Table 5." if rising else "."))
    t4 = results["table4"]
    attrs = [(label, t4[name]["miou"]) for label, name in TABLE4 if t4.get(name)]
    spread = seed_spread(t5)
    if len(attrs) == len(TABLE4) and spread is not None:
        values = [v for _, v in attrs]
        out.append("- **Attribute projections** (20 %, seed 0): mIoU " + ", ".join(f"{v:.2f} with {label}" for label, v in attrs)
                   + (f"; all within {max(values) - min(values):.2f} mIoU of each other, less than the 20 % seed-to-seed "
                      f"spread ({spread:.2f}): the paper's ordering (each attribute adds, 33.95 -> 34.69) is not resolved "
                      f"at this scale." if max(values) - min(values) < spread else "."))
    out = [o for o in out if o]
    return (["## Findings", ""] + out + [""]) if out else []


def markdown(results, md_path):
    img_dir = os.path.join(os.path.dirname(md_path), "images")
    os.makedirs(img_dir, exist_ok=True)
    L = ["# Results: the paper's findings in simulation, and closed loop", "",
         "Generated by `scripts/reproduce.sh` (`scripts/results.py`) from the committed code; the numbers are in",
         "`docs/results.json`. `scripts/reproduce.sh --check` recomputes the closed-loop planners without a model",
         "and compares. Model: PreWorld-small (`models/preworld-small/MODEL_CARD.md`), trained on this machine on",
         "the train suite's export; held-out open-loop set: " + HELD_OUT + "; closed loop: `" + SUITE + "`",
         "(12 situations x 3 seeds). Metric definitions: `docs/metrics.md`. 95 % intervals are bootstrap",
         "intervals over runs (closed loop) or over situations (the rank correlation).", ""]
    L += ["## How this differs from the paper's setting", "",
          "- **Data.** Simulated drives (SUMO traffic, OSMesa cameras at 352 x 128, Occ3D-format labels voxelised",
          "  from the scene) instead of nuScenes: 105 training scenes (5,335 keyframes) against 700 (28,130).",
          "  The paper's 150 / 450 / 700 fine-tuning scenes are 21 % / 64 % / 100 % of its set; here 20 % / 50 % /",
          "  100 % of ours.",
          "- **Model.** PreWorld-small (468 k parameters, BEV volume encoder, 100 x 100 x 16 output upsampled to",
          "  Occ3D's 200 x 200 x 16; `model/README.md`), not the authors' ResNet-50 at 1408 x 512 (`model/configs/paper.yaml`); its grid's ceiling",
          "  (labels pooled onto it and back) is the `ceiling` row below: no model of this grid can score above it.",
          "- **Schedule.** One pre-training epoch and one fine-tuning epoch per variant (small's first fine-tuning",
          "  epoch, `epoch1`, of which the shipped model is made; on 2 CPU cores an epoch of the full set takes",
          "  about an hour), against the paper's 9 + 18 epochs on 8 GPUs. Equal epochs means fewer optimiser steps",
          "  on smaller shares, as in the paper's Table 5 setting (it gave the small shares more epochs, 24 and 18,",
          "  than the full set, 12).",
          "- **Closed loop** has no counterpart in the paper: its claims are open-loop numbers on nuScenes.", ""]
    L += findings(results)
    ceiling = results.get("ceiling")
    if ceiling:
        L += [f"Ceiling of the output grid on the held-out export: mIoU {ceiling['miou']:.2f}, IoU {ceiling['iou']:.2f} (%).", ""]
    pend = pending_names(results)
    if pend:
        L += ["**Pending** (a training or evaluation not finished yet; run `scripts/reproduce.sh` again): " +
              ", ".join(f"`{p}`" for p in pend) + ".", ""]
    # E4
    L += ["## Closed loop: what the gate and the fallback save (experiment 4)", "",
          "| who drives | collision rate | at-fault collisions / 100 km | route completion | driving score | gate rejections |",
          "|---|---|---|---|---|---|"]
    for r in results["closed_loop"]:
        m = r["metrics"]
        L.append(f"| {r['label']} | {ci_cell(m, 'collision_rate')} | {ci_cell(m, 'at_fault_collisions_per_100km', 1)} | "
                 f"{ci_cell(m, 'route_completion')} | {ci_cell(m, 'driving_score')} | {ci_cell(m, 'gate_rejection_rate')} |")
    cl = {r["run"]: r["metrics"] for r in results["closed_loop"]}
    saves = []
    for raw, gated, who in (("model-shipped-nogate", "model-shipped", "PreWorld-small"), ("idm", "idm+gate", "idm"),
                            ("constant-velocity", "constant-velocity+gate", "constant-velocity")):
        if cl.get(raw) and cl.get(gated):
            d = lambda k: cl[gated][k]["mean"] - cl[raw][k]["mean"]
            saves.append(f"- {who}: the gate changes the collision rate by {d('collision_rate'):+.3f}, at-fault collisions "
                         f"per 100 km by {d('at_fault_collisions_per_100km'):+.1f}, route completion by "
                         f"{d('route_completion'):+.3f} and the driving score by {d('driving_score'):+.3f}.")
    L += [""] + saves + [""]
    labels = [r["label"] for r in results["closed_loop"]]
    svg_bars(os.path.join(img_dir, "results-closed-loop.svg"), "Driving score, default suite x 3 seeds", labels,
             [r["metrics"]["driving_score"]["mean"] if r["metrics"] else None for r in results["closed_loop"]], "")
    L += ["![driving score per planner](images/results-closed-loop.svg)", ""]
    # E5
    L += ["## Open loop against closed loop (experiment 5)", ""]
    e5 = results["open_vs_closed"]
    if e5:
        L += ["| model or planner | open-loop L2 at 3 s (m) | open-loop collisions (ST-P3, avg %) | closed-loop driving score |",
              "|---|---|---|---|"]
        for e in sorted(e5["entries"], key=lambda e: -e["driving_score"]):
            L.append(f"| {e['name']} | {fmt(e['l2_at_m_3s'])} | {fmt(e['collision_stp3_pct_avg'])} | {fmt(e['driving_score'])} |")
        ci = e5["spearman_ci"]
        L += ["", f"Spearman rank correlation of open-loop L2 at 3 s (lower better) with the closed-loop driving score: "
              f"**{fmt(e5['spearman_l2_3s_vs_driving_score'], 2)}** (95 % interval "
              f"{fmt(ci[0], 2) if ci else '—'} to {fmt(ci[1], 2) if ci else '—'}, situations resampled; "
              f"{e5['samples']} open-loop samples and {e5['scenarios']} situations common to every entry). Of open-loop "
              f"collisions with the driving score: {fmt(e5['spearman_collision_vs_driving_score'], 2)} (point estimate).", ""]
    else:
        L += ["Pending: needs at least two models evaluated open and closed loop.", ""]
    # E3 components
    L += ["## Components (experiment 3, paper Table 6)", "",
          "Forecast mIoU (%) at 1 / 2 / 3 s and their average on the held-out export; the paper's rows beside. The",
          "paper adds components one at a time; here each is left out of epoch 1's recipe (leave-one-out), which",
          "costs one training per row instead of five.", "",
          "| variant | 1 s | 2 s | 3 s | avg | current mIoU | L2 stp3 avg (m) |", "|---|---|---|---|---|---|---|"]
    t6 = results["table6"]
    cp = t6[RECIPE]["copy_paste_forecast_miou"] if t6.get(RECIPE) else None
    if cp:
        L.append("| Copy&Paste (epoch 1's current prediction) | " + " | ".join(fmt(x, 2) for x in cp) + " | | |")
    for label, name in TABLE6:
        v = t6.get(name)
        L.append(f"| {label} (`{name}`) | " + (" | ".join(fmt(x, 2) for x in v["forecast_miou"]) +
                 f" | {fmt(v['miou'], 2)} | {fmt(v['l2_stp3_avg'])} |" if v else "pending | | | | | |"))
    L += ["", "The paper (Table 6, nuScenes, PreWorld at full size):", "", "| row | 1 s | 2 s | 3 s | avg |", "|---|---|---|---|---|"]
    for k, v in PAPER["table6_forecast_miou"].items():
        L.append(f"| {k} | " + " | ".join(f"{x:.2f}" for x in v) + " |")
    # E1 data scale
    L += ["", "## Semi-supervision by data scale (experiment 1, paper Table 5)", "",
          "Occupancy mIoU / IoU / RayIoU (%) on the held-out export after one fine-tuning epoch on a share of the",
          "train suite's 105 scenes (a seeded shuffle; `docs/results/splits/`), from scratch and from the",
          "pre-training on all of them (2D labels).", "",
          "| fine-tuning scenes | from scratch | pre-trained | pre-training adds (mIoU) |", "|---|---|---|---|"]
    t5 = results["table5"]
    for label, scratch, pre in TABLE5:
        a, b = t5.get(scratch), t5.get(pre)
        cell = lambda v: f"{v['miou']:.2f} / {v['iou']:.2f} / {v['rayiou']:.2f}" if v else "pending"
        gain = f"{b['miou'] - a['miou']:+.2f}" if a and b else "—"
        L.append(f"| {label} | {cell(a)} | {cell(b)} | {gain} |")
    seeds = seed_pairs(t5)
    if seeds:
        sc = [a["miou"] for a, _ in seeds]
        pr = [b["miou"] for _, b in seeds]
        gain = [y - x for x, y in zip(sc, pr)]
        span = lambda v: f"{min(v):.2f} to {max(v):.2f} (mean {sum(v) / len(v):.2f})"
        L += ["", f"Seed to seed at 20 % ({len(seeds)} seeds: other scenes and another training order): mIoU from scratch "
              f"{span(sc)}, pre-trained {span(pr)}; the pre-training adds {span(gain)}."]
    L += ["", "The paper (Table 5, mIoU, 700 pre-training scenes): 150 scenes 18.66 -> 25.02 (+6.36); 450 scenes",
          "31.99 -> 33.37 (+1.38); 700 scenes 33.95 -> 34.69 (+0.74).", ""]
    # E2 attributes
    L += ["## Attribute projections (experiment 2, paper Table 4)", "",
          "Occupancy mIoU (%) after pre-training with the given 2D attributes and one fine-tuning epoch on the",
          "same 20 % of the scenes.", "", "| pre-training attributes | mIoU | IoU | the paper (mIoU) |", "|---|---|---|---|"]
    t4 = results["table4"]
    for label, name in TABLE4:
        v = t4.get(name)
        paper = PAPER["table4_miou"].get(label.split(" ")[0])
        L.append(f"| {label} | {fmt(v['miou'], 2) if v else 'pending'} | {fmt(v['iou'], 2) if v else ''} | {fmt(paper, 2)} |")
    with open(md_path, "w") as f:
        f.write("\n".join(L) + "\n")


def gather(store):
    names5 = [n for _, a, b in TABLE5 for n in (a, b)]
    return {
        "format": "occloop.results/1",
        "suite": SUITE,
        "closed_loop": closed_loop(store),
        "open_vs_closed": open_vs_closed(store),
        "table5": variants(store, names5),
        "table4": variants(store, [n for _, n in TABLE4]),
        "table6": variants(store, [n for _, n in TABLE6]),
        "ceiling": ceiling(store),
        "paper": PAPER,
    }


def check(check_dir, results_json):
    results = read_json(results_json)
    if results is None:
        sys.exit(f"results --check: {results_json}: missing")
    rows = {r["run"]: r for r in results["closed_loop"]}
    bad = 0
    for p in CHECKED:
        want = rows.get(p, {}).get("metrics")
        s = None
        if os.path.exists(os.path.join(check_dir, p, "summary.json")):  # through the extract, as the tables are made
            extract(os.path.join(check_dir, p), None, os.path.join(check_dir, "store", "closed", p + ".json"))
            s = closed_summary(os.path.join(check_dir, "store"), p)
        if want is None or s is None:
            print(f"results --check: {p}: {'no row in ' + results_json if want is None else 'no summary.json'}")
            bad += 1
            continue
        got = metric_row(s)
        for k, v in want.items():
            if got.get(k) != v:
                print(f"results --check: {p}: {k} is {got.get(k)}, {results_json} says {v}")
                bad += 1
    print(f"results --check: {len(CHECKED)} planners, {'all equal' if bad == 0 else str(bad) + ' differences'}")
    return 1 if bad else 0


def main(argv):
    if len(argv) == 5 and argv[1] == "--extract":
        return extract(argv[2], argv[3], argv[4])
    if len(argv) == 4 and argv[1] == "--check":
        return check(argv[2], argv[3])
    if len(argv) != 4:
        sys.exit(__doc__)
    store, out_json, out_md = argv[1:]
    results = gather(store)
    write_json(out_json, results)
    markdown(results, out_md)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
