#!/usr/bin/python3
"""Writes bench/RESULTS.md from the benchmark JSON files under BUILD/bench/.

Usage: make_results.py [BUILD_DIR] [OUTPUT]     (defaults: build, bench/RESULTS.md beside this script)

`make bench` runs it after the benchmarks (scripts/bench.sh). One row per target: the figure, the
measured value, what it is compared with, the verdict (met / not met), the date of the JSON file
(its modification time, UTC) and the machine it names. A missing JSON file or key gives a row
that says "not measured". The output depends only on the JSON files (their contents and
modification times): no clock, no environment. Standard library only.
"""

import datetime
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
MISSING = object()


def get(j, path, default=MISSING):
    """j["a"]["b"][0]... for path "a.b.0"; MISSING (or default) when any step is absent."""
    cur = j
    for part in path.split("."):
        if isinstance(cur, dict) and part in cur:
            cur = cur[part]
        elif isinstance(cur, list) and part.isdigit() and int(part) < len(cur):
            cur = cur[int(part)]
        else:
            return default
    return cur


def num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def fmt(v, digits=3):
    """A number with `digits` significant digits, no exponent for ordinary magnitudes."""
    if not num(v):
        return str(v)
    if v == 0:
        return "0"
    s = f"{v:.{digits}g}"
    if "e" in s:
        s = f"{v:.{max(0, digits - 1)}f}" if abs(v) >= 1 else f"{v:.{digits}g}"
    return s


def pct(v, digits=3):
    return fmt(100.0 * v, digits) + " %" if num(v) else str(v)


def ratio(v, digits=3):
    return fmt(v, digits) + "×" if num(v) else str(v)


def seconds(v, digits=3):
    return fmt(v, digits) + " s" if num(v) else str(v)


class Bench:
    """One JSON file: its data, date and machine (None when the file is missing or unreadable)."""

    def __init__(self, build, name):
        self.name = name
        self.file = os.path.join(build, "bench", name + ".json")
        self.data, self.problem = None, None
        try:
            with open(self.file, encoding="utf-8") as f:
                self.data = json.load(f)
            if not isinstance(self.data, dict):
                self.data, self.problem = None, "not a JSON object"
        except FileNotFoundError:
            self.problem = "no " + name + ".json"
        except (OSError, ValueError) as e:
            self.problem = f"{name}.json unreadable ({type(e).__name__})"
        self.date = ""
        if self.data is not None:
            mtime = os.stat(self.file).st_mtime
            self.date = datetime.datetime.fromtimestamp(int(mtime), datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")

    def machine(self):
        if self.data is None:
            return ""
        cpu = get(self.data, "machine.cpu", "")
        threads = get(self.data, "machine.threads", "")
        parts = [str(cpu).strip() or "unknown CPU"]
        if num(threads):
            parts.append(f"{threads} hardware threads")
        gl = get(self.data, "gl.renderer", None)
        if gl is None and isinstance(get(self.data, "gl", None), str):
            gl = self.data["gl"]
        if gl:
            parts.append("GL: " + str(gl).split("|")[0].strip())
        return ", ".join(parts)


class Row:
    def __init__(self, target, figure, baseline):
        self.target, self.figure, self.baseline = target, figure, baseline
        self.measured, self.verdict, self.date, self.machine = "not measured", "not measured", "", ""


def verdict_of(flag, computed):
    """The JSON's own flag when present, else the computed comparison."""
    if isinstance(flag, bool):
        return "met" if flag else "not met"
    if isinstance(computed, bool):
        return "met" if computed else "not met"
    return "not measured"


def row(benches, name, target, figure, baseline, measure):
    """measure(data) -> (measured text, verdict) or raises KeyError(key) for a missing key."""
    r = Row(target, figure, baseline)
    b = benches[name]
    if b.data is None:
        r.measured = f"not measured ({b.problem})"
        return r
    r.date, r.machine = b.date, b.machine()
    skipped = get(b.data, "skipped", None)
    if skipped:
        r.measured = f"not measured ({skipped})"
        return r
    try:
        r.measured, r.verdict = measure(b.data)
    except KeyError as e:
        r.measured = f"not measured (no usable `{e.args[0]}` in {name}.json)"
        r.verdict = "not measured"
    return r


def need(j, path, number=True):
    """The value at `path`; KeyError(path) when it is absent (or, for a number, not a number)."""
    v = get(j, path)
    if v is MISSING or v is None or (number and not num(v)):
        raise KeyError(path)
    return v


def at_most(v, limit):
    return num(v) and num(limit) and v <= limit


def at_least(v, limit):
    return num(v) and num(limit) and v >= limit


# --- the targets, in a fixed order ------------------------------------------------------------------

def render_row(benches, name, where):
    def m(j):
        r = need(j, "targets.close.bilinear_over_diffuse")
        limit = get(j, "targets.ratio_target", 1.3)
        s, d = get(j, "views.close.bilinear_paired.slf_ms_median"), get(j, "views.close.bilinear_paired.diffuse_ms_median")
        detail = f" (SLF {fmt(s)} ms, {fmt(1000.0 / s)} fps; diffuse {fmt(d)} ms)" if num(s) and num(d) and s > 0 else ""
        return ratio(r) + detail, verdict_of(get(j, "targets.ratio_met", None), at_most(r, limit))
    return row(benches, name, f"real-time render ≤ 1.3× the diffuse texture ({where})",
               "SLF frame time over the diffuse-texture shader's, 1920×1080, close view (99 % covered), 1024² × 128 × 4 SLF, "
               "texel shading, bilinear; median of paired batches",
               "≤ 1.3× the diffuse-texture shader on the same mesh, culling and mip filter", m)


def rows(benches):
    out = [render_row(benches, "render", "`bench render`"),
           render_row(benches, "render_gpu", "`bench/gpu_device.sh`: a GPU through the EGL device platform")]

    def room(j):
        r = need(j, "frame.ratio")
        s, d = get(j, "frame.slf_texel_trilinear_ms"), get(j, "frame.diffuse_trilinear_ms")
        detail = f" (SLF {fmt(s)} ms, diffuse {fmt(d)} ms)" if num(s) and num(d) else ""
        return ratio(r) + detail, verdict_of(None, at_most(r, get(j, "frame.target_ratio", 1.5)))
    out.append(row(benches, "room", "whole room ≤ 1.5× the diffuse texture",
                   "cushion-room package (12 SLF objects) at 1920×1080, overview camera, texel shading, trilinear; "
                   "median of the per-pair ratios",
                   "≤ 1.5× the diffuse-texture shader on the same meshes, atlases and filter", room))

    def large_precompute(j):
        t = need(j, "precompute.seconds")
        tri, load = get(j, "scene.triangles"), get(j, "load_average_before", "")
        detail = f" ({fmt(tri / 1e6)} M triangles; load average before: {load})" if num(tri) else ""
        return seconds(t) + detail, verdict_of(get(j, "precompute.met", None),
                                               at_most(t, get(j, "precompute.target_seconds", 600)))
    out.append(row(benches, "large", "generated office: preview precompute ≤ 10 min",
                   "`slf scene generate` (200 objects), imported at 16 texels/m, `slf precompute --quality preview`, "
                   "2 cores of a shared machine",
                   "≤ 600 s", large_precompute))

    def large_frame(j):
        err = get(j, "frame.error", None)
        if isinstance(err, str):
            return "not drawn: " + err.split(": ", 1)[-1], "not measured"
        r = need(j, "frame.ratio")
        return ratio(r), verdict_of(get(j, "frame.met", None), at_most(r, get(j, "frame.target_ratio", 1.3)))
    out.append(row(benches, "large", "generated office: frame ≤ 1.3× the diffuse texture",
                   "its package at 1920×1080, overview camera, texel shading, trilinear; median of the per-pair ratios",
                   "≤ 1.3× the diffuse-texture shader on the same meshes, atlases and filter", large_frame))

    def swap(j):
        t, e = need(j, "swap_subsample.seconds_swap"), need(j, "swap_subsample.error_over_cold")
        ok = at_most(t, get(j, "swap_subsample.target_seconds", 10)) and at_most(
            e, get(j, "swap_subsample.target_error_over_cold_at_most", 1.05))
        return f"{seconds(t)}, error {ratio(e, 4)} the cold fit's", verdict_of(get(j, "swap_subsample.met", None), ok)
    out.append(row(benches, "swap", "material swap ≤ 10 s, error within 5 %",
                   "`slf swap`'s schedule at paper scale: convolution + compression + write, 1024² texels, 128 × 4, 2 threads "
                   "(leather-light → fabric, projections cached)",
                   "≤ 10 s; relative RMS ≤ 1.05× a cold full fit of the same Lo", swap))

    def compress_time(section):
        def m(j):
            t = need(j, section + ".end_to_end_seconds_median")
            seeds = get(j, section + ".seeds")
            detail = f" (median of {seeds} seeds)" if num(seeds) else ""
            return seconds(t) + detail, verdict_of(get(j, section + ".met_time", None),
                                                   at_most(t, get(j, section + ".target_seconds_at_most", 15)))
        return m

    def compress_error(section):
        def m(j):
            r = need(j, section + ".relative_rms_over_previous")
            rms = get(j, section + ".relative_rms_median")
            detail = f" (relative RMS {pct(rms, 4)})" if num(rms) else ""
            return ratio(r, 4) + detail, verdict_of(
                get(j, section + ".met_quality", None),
                at_most(r, get(j, section + ".target_relative_rms_over_previous_at_most", 1.02)))
        return m

    for section, what in (("paper_scale", "synthetic 1024² SLF"), ("cushion_lo", "path-traced cushion Lo")):
        out.append(row(benches, "compress", f"compression ≤ 15 s ({what})",
                       f"`slf compress` end to end (read HALF EXR, fit, mip levels, write .slfc), {what}, parabolic 8×8, "
                       "128 × 4, 2 threads",
                       "≤ 15 s on 2 cores (the paper: 2 h on one 2.4 GHz CPU)", compress_time(section)))
        out.append(row(benches, "compress", f"compression error within 2 % ({what})",
                       "relative RMS over that of the converged reference schedule (one 131072-row warm start, then up to 30 iterations on all "
                       "texels), geometric mean of the per-seed ratios",
                       "≤ 1.02× the converged schedule's error, same seeds and data", compress_error(section)))

    def ratio_vs_paper(j):
        r = need(j, "cushion_lo.quality_seed_1.ratio_zip_half_over_file")
        synth = get(j, "paper_scale.quality_seed_1.ratio_zip_half_over_file")
        detail = f" (synthetic SLF 1:{fmt(synth)})" if num(synth) else ""
        return f"1:{fmt(r)}" + detail, verdict_of(None, at_least(r, 24))
    out.append(row(benches, "compress", "compression ratio of the paper (1:24)",
                   "`.slfc` file against the same SLF as a ZIP (lossless) HALF OpenEXR, path-traced cushion Lo, 128 × 4",
                   "the paper's 1:24 against losslessly compressed 16-bit OpenEXR (220 MB → 9 MB)", ratio_vs_paper))

    def peak(j):
        r = need(j, "paper_scale.peak_over_raw")
        return ratio(r) + " raw float", verdict_of(None, at_most(r, 3))
    out.append(row(benches, "compress", "compression memory ≤ 3× the raw SLF",
                   "peak resident memory of the paper-scale compression benchmark over the SLF's raw float size",
                   "≤ 3× the raw float SLF", peak))

    def sgemm(j):
        r = need(j, "reassignment_vs_sgemm.ratio_pass_over_blocked_sgemm_2_threads")
        return ratio(r), verdict_of(get(j, "reassignment_vs_sgemm.met", None),
                                    at_most(r, get(j, "reassignment_vs_sgemm.target_ratio_at_most", 2)))
    out.append(row(benches, "compress", "reassignment pass ≤ 2× SGEMM",
                   "one reassignment pass of the fit at paper scale, 2 threads",
                   "≤ 2× OpenBLAS SGEMM of the same shape, blocked like the pass", sgemm))

    def local_vs_global(j):
        r = need(j, "quality_paper_scale.ratio_local_over_pca")
        return ratio(r), verdict_of(get(j, "quality_paper_scale.met", None),
                                    at_most(r, get(j, "quality_paper_scale.target_ratio_at_most", 0.5)))
    out.append(row(benches, "compress", "local PCA ≤ ½ the error of global PCA",
                   "relative RMS of local PCA (128 × 4) over global PCA's at equal payload bytes, synthetic 1024² SLF",
                   "≤ 0.5× global PCA (the paper's reason for local PCA)", local_vs_global))

    def generate(j):
        s = need(j, "target.best_speedup_within_error")
        basis = str(get(j, "target.best_basis_within_error", "?"))
        lights = get(j, "target.best_speedup_within_error_vs_lights")
        detail = f" ({basis}; {ratio(lights)} against the exact 81-direction quadrature)" if num(lights) else f" ({basis})"
        return ratio(s) + detail, verdict_of(get(j, "target.met", None), at_least(s, get(j, "target.min_speedup", 20)))
    out.append(row(benches, "generate", "generation ≥ 20× naive at ≤ 2 % error",
                   "convolution of cushion-box's baked Li with leather-light in the fastest basis within 2 % relative RMS, "
                   "64² texels, 768 → 64 directions",
                   "≥ 20× naive 768-direction quadrature (the paper: 10-20×)", generate))

    def bake(j):
        r = need(j, "throughput_ratio")
        return fmt(r), verdict_of(get(j, "throughput_target_met", None), at_least(r, get(j, "throughput_target", 0.5)))
    out.append(row(benches, "bake", "path tracing ≥ 0.5× raw Embree",
                   "time raw Embree takes for the path tracer's closest-hit and shadow rays over the path tracer's time, "
                   "cushion-box, 2 threads",
                   "≥ 0.5 of raw Embree rays of the same kinds, same scene and run", bake))

    for name, what in (("compress_strong", "paper-scale compression"), ("bake_strong_longer", "incoming bake, 96², 144 tiles"),
                       ("bake_strong", "incoming bake, 48², 36 tiles")):
        def dist(j, name=name):
            r = need(j, name + ".ratio_of_threaded_speed")
            a, b = get(j, name + ".median_one_process_2_threads"), get(j, name + ".median_two_ranks_1_thread")
            detail = f" ({seconds(a)} vs {seconds(b)})" if num(a) and num(b) else ""
            return fmt(r) + detail, verdict_of(get(j, name + ".meets_target", None), at_least(r, get(j, name + ".target_ratio", 0.9)))
        out.append(row(benches, "dist", f"2 MPI ranks ≥ 0.9 of 2 threads ({what})",
                       "one process with 2 threads over `mpirun -np 2` with 1 thread each (times include mpirun's start-up)",
                       "≥ 0.9 of the threaded speed on the same 2 cores", dist))

    def gltf_import(j):
        cases = need(j, "cases", number=False)
        if not isinstance(cases, list) or not cases:
            raise KeyError("cases")
        limit = get(j, "target_seconds", 10)
        parts, ok = [], True
        for c in cases:
            t = get(c, "import_seconds_median")
            parts.append(f"{get(c, 'name', '?')} {seconds(t)}")
            met = get(c, "meets_target", None)
            ok = ok and (met if isinstance(met, bool) else at_most(t, limit))
        return ", ".join(parts), verdict_of(None, ok)
    out.append(row(benches, "import", "1 M-triangle glTF import ≤ 10 s",
                   "`slf scene import` of generated 1 M-triangle .glb scenes (lightmap kept, or every atlas generated), "
                   "2 threads, median of 3 (one run for the 1 M-triangle mesh without uvs)",
                   "≤ 10 s each on 2 cores", gltf_import))

    def atlas(j):
        t = need(j, "generate_atlas_seconds_median")
        p = get(j, "parse_obj_seconds_median")
        detail = f" (OBJ parse of the same mesh {seconds(p)})" if num(p) else ""
        return seconds(t) + detail, verdict_of(None, at_most(t, get(j, "target_seconds", 10)))
    out.append(row(benches, "atlas", "atlas generation ≤ 10 s",
                   "lightmap uvs (segmentation, LSCM, packing) for a 100 k-triangle mesh without uvs, median of 3",
                   "≤ 10 s on 2 cores", atlas))

    def exr_io(j):
        h, f = need(j, "half.read_peak_rss_over_raw_float"), get(j, "float.read_peak_rss_over_raw_float")
        exact = get(j, "float.round_trip_exact")
        text = f"HALF {ratio(h)}, FLOAT {ratio(f)} raw float" if num(f) else f"HALF {ratio(h)} raw float"
        if isinstance(exact, bool):
            text += ", FLOAT round trip " + ("bit-exact" if exact else "NOT bit-exact")
        return text, "no number set"
    out.append(row(benches, "slf_io", "SLF file read near raw size",
                   "peak memory of `slf info` reading a 1024² × 64 SLF, over its raw float size",
                   "near the raw float size (no limit set)", exr_io))

    # Whole frames (bench/time_to_error.py): the preview preset's point (4 spp) of the default route.
    def frame(scene, limit):
        def m(j):
            points = need(j, f"scenes.{scene}.shared + denoised", number=False)
            old = get(j, f"scenes.{scene}.independent", [])
            p = next((q for q in points if q.get("spp") == 4), None)
            if p is None or not num(p.get("relative_rmse_1x1")):
                raise KeyError(f"scenes.{scene}.shared + denoised (spp 4)")
            o = next((q for q in old if q.get("spp") == 4), None)
            text = (f"{pct(p['relative_rmse_1x1'])} per pixel (5×5 {pct(p['relative_rmse_5x5'])}), mean {fmt(p['mean_ratio'])}, "
                    f"firefly p99.9 {fmt(p['firefly_p999'])}, precompute {seconds(p['precompute_seconds'])}")
            if num(p.get("reference_noise_1x1")):
                text += f" (the reference's own noise {pct(p['reference_noise_1x1'])} per pixel)"
            paths = next((q for q in get(j, f"scenes.{scene}.paths", []) if q.get("spp") == 4), None)
            if paths and num(paths.get("relative_rmse_1x1")):
                text += (f"; scattered light from paths instead of photons: {pct(paths['relative_rmse_1x1'])}, p99.9 "
                         f"{fmt(paths['firefly_p999'])}, {seconds(paths['precompute_seconds'])}")
            if o and num(o.get("relative_rmse_1x1")):
                text += f"; independent paths, no denoising: {pct(o['relative_rmse_1x1'])}, p99.9 {fmt(o['firefly_p999'])}"
            ok = at_most(p["relative_rmse_1x1"], limit) and at_most(p["firefly_p999"], 0.35) and abs(p["mean_ratio"] - 1) <= 0.02
            return text, verdict_of(None, ok)
        return m
    for scene, label, limit in (("cushion-room", "cushion-room (mirror walls), camera overview", 0.06),
                                ("gltf-room", "the demo's glTF room, camera door", 0.06),
                                ("interior", "Blender-style interior (emissive ceiling panel), camera Camera", 0.06)):
        out.append(row(benches, "time_to_error", f"whole frame ≤ {pct(limit, 2)} at preview, p99.9 ≤ 0.35: {label}",
                       "relative RMSE of luminance per pixel (1×1) of `slf render` against slfkit's path tracer (two seeds of "
                       "512 spp, noise removed), mean ratio, 99.9th percentile of |ratio − 1|; preview preset, 4 spp",
                       "≤ 6 % per pixel, mean within 2 %, p99.9 ≤ 0.35 (the old route: independent paths, no denoiser)",
                       frame(scene, limit)))
    # Block-compressed weights and zstd files (bench/block_weights.cpp), against HALF 128 x 4 in the same run.
    def block(case, what):
        def m(j):
            e = need(j, f"{case}.entries", number=False)
            bc4, u8 = e.get("bc4_128x4"), e.get("u8_128x4")
            if not bc4 or not u8:
                raise KeyError(f"{case}.entries.bc4_128x4")
            if what == "rms":
                return (f"BC4 {ratio(bc4['rms_ratio'], 4)} (relative RMS {pct(bc4['relative_rms'], 4)}; 128 × 5: "
                        f"{ratio(get(e, 'bc4_128x5.rms_ratio', float('nan')), 4)}, 128 × 6: "
                        f"{ratio(get(e, 'bc4_128x6.rms_ratio', float('nan')), 4)}); u8 {ratio(u8['rms_ratio'], 4)}",
                        verdict_of(bc4.get("rms_target_met"), None))
            if what == "gpu":
                return (f"BC4 {ratio(bc4['gpu_ratio'])} smaller ({bc4['gpu_bytes']} B) at {ratio(bc4['rms_ratio'], 3)} the error; "
                        f"u8 {ratio(u8['gpu_ratio'])} at {ratio(u8['rms_ratio'], 3)}", verdict_of(bc4.get("gpu_target_met"), None))
            if what == "file":
                return (f"BC4 + zstd 19 {ratio(bc4['file_ratio_zstd19'])} smaller; u8 + zstd 19 {ratio(u8['file_ratio_zstd19'])} "
                        f"(at {ratio(u8['rms_ratio'], 3)} the error)", verdict_of(bc4.get("file_target_met"), None))
            if what == "compress":
                return (f"BC4 {ratio(bc4['compress_time_ratio'])} ({seconds(bc4['compress_seconds'])} vs "
                        f"{seconds(get(e, 'half_128x4.compress_seconds', float('nan')))})",
                        verdict_of(bc4.get("compress_time_target_met"), None))
            tex = need(j, f"{case}.frames.bc4_128x4.texel.ratio_median")
            frag = get(j, f"{case}.frames.bc4_128x4.fragment.ratio_median")
            bc5 = get(j, f"{case}.frames.bc5_128x4.texel.ratio_median")
            return (f"BC4 texel shading {ratio(tex)}, fragment {ratio(frag)}; BC5 texel {ratio(bc5)}",
                    verdict_of(get(j, f"{case}.frames.bc4_128x4.texel.target_met", None), None))
        return m
    for case, label in (("paper_scale", "synthetic 1024² SLF"), ("small", "synthetic 256² SLF")):
        base = "HALF 128 × 4 weights in the same run"
        out.append(row(benches, "block_weights", f"block weights: error within 2 % ({label})",
                       "relative RMS of `--weights bc4` (and u8) over HALF's, 128 × 4, same fit schedule and seed", base,
                       block(case, "rms")))
        out.append(row(benches, "block_weights", f"block weights: GPU bytes ≥ 4× smaller at equal error ({label})",
                       "payload bytes (what the renderer uploads) of BC4 weights over HALF's", base, block(case, "gpu")))
        out.append(row(benches, "block_weights", f"block weights: files ≥ 6× smaller at equal error ({label})",
                       "`.slfc` bytes, zstd frame (level 19), over HALF's OpenEXR ZIP file", base, block(case, "file")))
        out.append(row(benches, "block_weights", f"block weights: compression ≤ 1.2× ({label})",
                       "compress() seconds with BC4 weights over HALF's (noisy on a shared machine)", base,
                       block(case, "compress")))
    out.append(row(benches, "block_weights", "block weights: frame ≤ 1.1× (synthetic 1024² SLF)",
                   "1920×1080 frame time, cube sphere, trilinear, BC4 (BC5) weights over HALF's; median of paired batches",
                   "HALF 128 × 4 weights in the same run", block("paper_scale", "frame")))
    return out


def cell(s):
    return str(s).replace("|", "\\|").replace("\n", " ")


def render(build, out_rows):
    L = ["# Measured figures",
         "",
         "Generated by `bench/make_results.py` from `" + os.path.join(build, "bench") + "/*.json`; never edit it by hand.",
         "Regenerate: `make bench` (runs the benchmarks, then this script) or `python3 bench/make_results.py build`.",
         "",
         "One row per target: the current measurement only (earlier runs are in the git history of this file). "
         "*Measured on* is the modification time of the benchmark's JSON file (UTC); *machine* is what the benchmark "
         "recorded. A target whose benchmark did not run, or whose JSON lacks the figure, says *not measured*.",
         "",
         "| target | figure | measured | compared with | verdict | measured on | machine |",
         "|---|---|---|---|---|---|---|"]
    for r in out_rows:
        verdict = f"**{r.verdict}**" if r.verdict in ("met", "not met") else r.verdict
        L.append("| " + " | ".join(cell(x) for x in (r.target, r.figure, r.measured, r.baseline, verdict, r.date, r.machine)) + " |")
    L += ["",
          "Targets measured by `make demo` rather than `make bench` (see `out/demo/report.md` after a run): the whole demo "
          "in ≤ 5 min once built (`out/demo/timings.tsv`), and the trust report's real-time vs path-traced error "
          "(`slf fidelity`, `out/demo/fidelity.json`).",
          ""]
    return "\n".join(L)


def main(argv):
    if any(a in ("-h", "--help") for a in argv[1:]):
        print(__doc__.strip())
        return 0
    if len(argv) > 3:
        print("usage: make_results.py [BUILD_DIR] [OUTPUT]", file=sys.stderr)
        return 2
    build = argv[1] if len(argv) > 1 else "build"
    output = argv[2] if len(argv) > 2 else os.path.join(HERE, "RESULTS.md")
    names = ["render", "render_gpu", "room", "large", "swap", "compress", "generate", "bake", "dist", "import", "atlas", "slf_io",
             "time_to_error", "block_weights"]
    benches = {n: Bench(build, n) for n in names}
    text = render(build, rows(benches))
    # Atomic: a temporary file in the same folder, renamed over the output.
    folder = os.path.dirname(os.path.abspath(output))
    fd, tmp = tempfile.mkstemp(prefix=".RESULTS.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, output)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    measured = sum(1 for n in names if benches[n].data is not None)
    print(f"make_results: {output} ({measured} of {len(names)} benchmark files found in {os.path.join(build, 'bench')})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
