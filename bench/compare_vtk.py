"""volcast against VTK's volume mappers, speed against error, on the same machine (bench/compare-vtk.sh).

For each suite scene (bench/compare/*.json): the exact picture of the scene contract from volcast's CPU
reference, volcast at several steps (uniform and adaptive) and tolerances, and VTK's fixed-point CPU ray
caster and its GPU ray caster (on whatever OpenGL the machine has: Mesa llvmpipe here, through OSMesa) at
several sample distances. Each renderer's frame time is the median of its frames after a warm-up; the sweeps alternate
(volcast, VTK, volcast, VTK) and each configuration keeps its faster sweep, since this machine's timings
drift. Error is the RGBA RMSE of frame 0 against the reference.

How VTK is set up to render the contract: the volume's voxel centres at volcast's (VTK's image data
spans first to last voxel centre, half a voxel short of volcast's box on each side, where the contract
clamps the field: that difference is VTK's to carry), the same camera (eye, target, up, vertical field of
view), the TF's colour and opacity points with ScalarOpacityUnitDistance = opacity_unit, trilinear
interpolation, its own sample distance in world units (steps x the smallest spacing), no automatic
sample-distance adjustment, image sample distance 1, jittering off, shading with the headlight for lit
scenes. VTK renders into an 8-bit framebuffer; its alpha there is not the image's, so its alpha is taken as
the opaque background's 1 (the reference's too).

Writes OUT/compare-vtk.csv, OUT/compare-vtk.md and OUT/compare-vtk.png (log-log time against RMSE).
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402

import OpenEXR  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SUITE = ["head-dvr", "head-lit", "head-mip", "head-iso", "blobs-dense", "blobs-sparse", "blobs-512"]
# Frames per setting where one takes seconds: the 512^3 blobs (512 MiB of float voxels).
MAX_FRAMES = {"blobs-512": 2}
VOLCAST_STEPS = [0.5, 1, 2, 4]
VOLCAST_TOLERANCES = [2e-3, 8e-3]
VTK_SAMPLE_DISTANCES = [0.5, 1, 2]


def read_exr(path):
    with OpenEXR.File(path) as f:
        channels = f.channels()
        if "RGBA" in channels:
            rgba = np.asarray(channels["RGBA"].pixels, dtype=np.float64)
        else:
            rgba = np.stack([np.asarray(channels[c].pixels, dtype=np.float64) for c in "RGBA"], axis=-1)
    return rgba.reshape(-1, 4)


def rmse(a, b):
    d = a - b
    return float(np.sqrt(np.mean(d * d))), float(np.max(np.abs(d)))


def reference(scene_path, out, tool):
    """The exact image and the volume as float32, cached by the scene's text."""
    name = os.path.splitext(os.path.basename(scene_path))[0]
    text = open(scene_path, "rb").read()
    stamp = os.path.join(out, name + ".ref.json")
    ref_exr = os.path.join(out, name + ".ref.exr")
    raw = os.path.join(out, name + ".raw")
    if os.path.exists(stamp):
        meta = json.load(open(stamp))
        if meta.get("scene") == text.decode() and os.path.exists(ref_exr) and os.path.exists(raw):
            return meta, read_exr(ref_exr), raw
    start = time.time()
    result = subprocess.run([tool, scene_path, ref_exr, "--volume-raw", raw], check=True, capture_output=True,
                            text=True)
    meta = json.loads(result.stdout)
    meta["scene"] = text.decode()
    meta["seconds"] = time.time() - start
    json.dump(meta, open(stamp, "w"))
    print(f"  reference for {name}: {meta['seconds']:.0f} s", flush=True)
    return meta, read_exr(ref_exr), raw


def run_volcast(volcast, scene_path, out, name, frames, setting):
    """volcast renders `frames` frames of the same camera (a 0-degree orbit); the median total_ms of the
    frames after the first, and frame 0's pixels. The frames are uncompressed float EXR: VTK's timed
    Render() writes no file, and on two cores deflating the previous frame takes time from the next one's
    rays (10-30 ms a 512x512 frame here)."""
    folder = os.path.join(out, "volcast", name)
    os.makedirs(folder, exist_ok=True)
    stats = os.path.join(folder, "stats.jsonl")
    pattern = os.path.join(folder, "f_%d.exr")
    command = [volcast, "render", "-q", scene_path, "--stats", stats]
    if setting.startswith("render.tolerance"):
        command += ["--unset", "render.step"]
    command += ["--set", f"animation={{\"frames\": {frames}, \"orbit\": {{\"degrees\": 0}}}}",
                f"output.path={json.dumps(pattern)}", "output.pixel_type=\"float\"",
                "output.compression=\"none\""]
    command += setting.split()  # one or more overrides, none with a space
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    lines = [json.loads(line) for line in open(stats)]
    total = statistics.median(line["total_ms"] for line in lines[1:])
    dispatch = statistics.median(line["dispatch_ms"] for line in lines[1:])
    return total, dispatch, read_exr(pattern % 0), lines[0]


class VtkScene:
    """One scene in VTK, built once; render() times `frames` renders at a mapper and sample distance."""

    def __init__(self, scene, meta, raw):
        self.scene = scene
        dims = meta["dims"]
        spacing = meta["spacing"]
        values = np.fromfile(raw, dtype=np.float32)
        image = vtk.vtkImageData()
        image.SetDimensions(*dims)
        image.SetSpacing(*spacing)
        # volcast's box is centred where its file places it (the origin without a frame), with voxel centres
        # half a spacing in from its faces.
        centre = meta.get("centre", [0.0, 0.0, 0.0])
        image.SetOrigin(*[c - 0.5 * d * s + 0.5 * s for c, d, s in zip(centre, dims, spacing)])
        array = numpy_support.numpy_to_vtk(values, deep=True)
        image.GetPointData().SetScalars(array)
        self.image = image
        self.min_spacing = min(spacing)
        render = scene.get("render", {})
        self.width, self.height = render.get("width", 512), render.get("height", 512)
        self.mode = render.get("mode", "dvr")
        self.background = render.get("background", [0, 0, 0, 0])
        tf = scene["transfer_function"]
        self.color = vtk.vtkColorTransferFunction()
        self.opacity = vtk.vtkPiecewiseFunction()
        for v, r, g, b, a in tf["points"]:
            self.color.AddRGBPoint(v, r, g, b)
            self.opacity.AddPoint(v, a)
        self.prop = vtk.vtkVolumeProperty()
        self.prop.SetColor(self.color)
        self.prop.SetScalarOpacity(self.opacity)
        self.prop.SetInterpolationTypeToLinear()
        self.prop.SetScalarOpacityUnitDistance(tf.get("opacity_unit", self.min_spacing))
        if render.get("shading") == "phong":
            phong = render.get("phong", {})
            self.prop.ShadeOn()
            self.prop.SetAmbient(phong.get("ka", 0.2))
            self.prop.SetDiffuse(phong.get("kd", 0.7))
            self.prop.SetSpecular(phong.get("ks", 0.3))
            self.prop.SetSpecularPower(phong.get("shininess", 32))
        else:
            self.prop.ShadeOff()

    def pipeline(self, mapper_kind, sample_distance):
        window = vtk.vtkRenderWindow()
        window.SetOffScreenRendering(1)
        window.SetSize(self.width, self.height)
        renderer = vtk.vtkRenderer()
        renderer.SetBackground(*self.background[:3])
        window.AddRenderer(renderer)
        if mapper_kind == "fixed-point":
            mapper = vtk.vtkFixedPointVolumeRayCastMapper()
            mapper.SetInteractiveSampleDistance(sample_distance * self.min_spacing)
            mapper.SetNumberOfThreads(os.cpu_count() or 2)
        else:
            mapper = vtk.vtkOpenGLGPUVolumeRayCastMapper()
            mapper.SetUseJittering(0)
        mapper.SetInputData(self.image)
        mapper.SetAutoAdjustSampleDistances(0)
        mapper.SetSampleDistance(sample_distance * self.min_spacing)
        mapper.SetImageSampleDistance(1.0)
        if self.mode == "mip":
            mapper.SetBlendModeToMaximumIntensity()
        elif self.mode == "iso":
            # The GPU mapper's isosurface blend: the first crossing of each value, coloured and lit by the
            # property (the fixed-point mapper has no isosurface mode).
            mapper.SetBlendModeToIsoSurface()
            for k, surface in enumerate(self.scene["render"]["isosurfaces"]):
                self.prop.GetIsoSurfaceValues().SetValue(k, surface["value"])
        volume = vtk.vtkVolume()
        volume.SetMapper(mapper)
        volume.SetProperty(self.prop)
        renderer.AddVolume(volume)
        cam = self.scene["camera"]
        camera = renderer.GetActiveCamera()
        camera.SetPosition(*cam["eye"])
        camera.SetFocalPoint(*cam["target"])
        camera.SetViewUp(*cam.get("up", [0, 0, 1]))
        camera.SetViewAngle(cam.get("fov_y", 30))
        renderer.ResetCameraClippingRange()
        return window, volume, camera

    def render(self, mapper_kind, sample_distance, frames):
        window, volume, _ = self.pipeline(mapper_kind, sample_distance)
        window.Render()  # warm-up: textures, shaders, tables
        times = []
        for _ in range(frames):
            volume.Modified()
            start = time.perf_counter()
            window.Render()
            times.append((time.perf_counter() - start) * 1e3)
        grab = vtk.vtkWindowToImageFilter()
        grab.SetInput(window)
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        out = grab.GetOutput()
        w, h, _ = out.GetDimensions()
        rgb = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, 3)[::-1] / 255.0
        rgba = np.concatenate([rgb, np.ones((h, w, 1))], axis=-1).reshape(-1, 4)
        window.Finalize()
        return statistics.median(times), rgba


def orbit_volcast(volcast, scene_path, out, frames, setting):
    """The whole volcast process for an orbit of `frames` PNG frames: load, pipeline, render, write."""
    folder = os.path.join(out, "orbit", "volcast")
    os.makedirs(folder, exist_ok=True)
    command = [volcast, "render", "-q", scene_path, "--set",
               f"animation={{\"frames\": {frames}, \"orbit\": {{\"axis\": [0, 0, 1], \"degrees\": 360}}}}",
               f"output.path={json.dumps(os.path.join(folder, 'f_%02d.png'))}"]
    if setting.startswith("render.tolerance"):
        command[4:4] = ["--unset", "render.step"]
    command += setting.split()
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def orbit_vtk(scene, raw, meta, mapper_kind, distance, frames, out):
    """VTK's loop for the same orbit, timed from reading the volume to the last PNG written: the data,
    the pipeline, each frame rendered, read back and written."""
    folder = os.path.join(out, "orbit", "vtk-" + mapper_kind)
    os.makedirs(folder, exist_ok=True)
    start = time.perf_counter()
    vtk_scene = VtkScene(scene, meta, raw)
    window, volume, camera = vtk_scene.pipeline(mapper_kind, distance)
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    writer = vtk.vtkPNGWriter()
    writer.SetInputConnection(grab.GetOutputPort())
    for f in range(frames):
        if f:
            camera.Azimuth(360.0 / frames)
        window.Render()
        grab.Modified()
        writer.SetFileName(os.path.join(folder, f"f_{f:02d}.png"))
        writer.Write()
    seconds = time.perf_counter() - start
    window.Finalize()
    return seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default=os.path.join(ROOT, "out", "bench", "compare-vtk"))
    parser.add_argument("--volcast", default=os.path.join(ROOT, "build", "volcast"))
    parser.add_argument("--tool", default=os.path.join(ROOT, "build", "bench", "volcast_reference_image"))
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--sweeps", type=int, default=2)
    parser.add_argument("--scene", action="append", help="suite scenes to run (default: all)")
    parser.add_argument("--quick", action="store_true", help="one tiny scene, one setting each: a smoke test")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    names = ["tiny"] if args.quick else (args.scene or SUITE)
    steps = [1] if args.quick else VOLCAST_STEPS
    tolerances = [8e-3] if args.quick else VOLCAST_TOLERANCES
    distances = [1] if args.quick else VTK_SAMPLE_DISTANCES
    frames = 2 if args.quick else args.frames
    sweeps = 1 if args.quick else args.sweeps
    rows = []
    orbit_rows = {}
    for name in names:
        scene_path = os.path.join(ROOT, "bench", "compare", name + ".json")
        scene = json.load(open(scene_path))
        meta, ref, raw = reference(scene_path, args.out, args.tool)
        mode = scene.get("render", {}).get("mode", "dvr")
        vtk_scene = VtkScene(scene, meta, raw)
        scene_frames = min(frames, MAX_FRAMES.get(name, frames))
        configs = []
        if mode == "dvr":
            configs += [("volcast", f"step {s}", f"render.step={s}") for s in steps]
            configs += [("volcast", f"adaptive step {s}", f"render.step={s} render.adaptive_steps=true")
                        for s in (steps if not args.quick else [])]
            configs += [("volcast", f"tolerance {t:g}", f"render.tolerance={t}") for t in tolerances]
        else:
            configs += [("volcast", "exact", "")]
        mappers = ("gpu",) if mode == "iso" else ("fixed-point", "gpu")
        vtk_configs = [(m, d) for m in mappers for d in distances]
        best = {}
        for sweep in range(sweeps):
            for renderer, label, setting in configs:
                total, dispatch, image, first = run_volcast(args.volcast, scene_path, args.out,
                                                            f"{name}-{label.replace(' ', '-')}", scene_frames + 1, setting)
                key = (renderer, label)
                if key not in best or total < best[key]["ms"]:
                    e, m = rmse(image, ref)
                    best[key] = {"ms": total, "dispatch_ms": dispatch, "rmse": e, "max": m,
                                 "estimate": first["error"].get("rms"), "step": first.get("step")}
            for mapper, distance in vtk_configs:
                ms, image = vtk_scene.render(mapper, distance, scene_frames)
                key = ("vtk " + mapper, f"sample distance {distance}")
                if key not in best or ms < best[key]["ms"]:
                    e, m = rmse(image, ref)
                    best[key] = {"ms": ms, "dispatch_ms": None, "rmse": e, "max": m, "estimate": None,
                                 "step": distance}
        for (renderer, label), r in best.items():
            rows.append({"scene": name, "renderer": renderer, "setting": label, **r})
            print(f"{name:13s} {renderer:16s} {label:22s} {r['ms']:8.1f} ms  RMSE {r['rmse']:.3g}  max {r['max']:.3g}",
                  flush=True)
    if not args.quick and "head-dvr" in names:
        # The 36-frame head orbit, whole jobs: volcast at the step and tolerance nearest VTK fixed-point's
        # error, VTK fixed-point at its default-like sample distance 1.
        scene_path = os.path.join(ROOT, "bench", "compare", "head-dvr.json")
        scene = json.load(open(scene_path))
        meta, _, raw = reference(scene_path, args.out, args.tool)
        for sweep in range(sweeps):
            for label, setting in (("volcast step 2", "render.step=2"), ("volcast tolerance 0.008",
                                                                         "render.tolerance=0.008")):
                seconds = orbit_volcast(args.volcast, scene_path, args.out, 36, setting)
                orbit_rows.setdefault(label, []).append(seconds)
            seconds = orbit_vtk(scene, raw, meta, "fixed-point", 1, 36, args.out)
            orbit_rows.setdefault("vtk fixed-point sample distance 1", []).append(seconds)
        for label, times in orbit_rows.items():
            print(f"orbit 36 frames  {label:36s} {min(times):6.2f} s", flush=True)
    write_outputs(rows, args.out, {k: min(v) for k, v in orbit_rows.items()})
    if args.quick:
        return check_quick(rows)
    return 0


def check_quick(rows):
    """The smoke test's verdict: every renderer rendered, with finite times and errors, and volcast at step 1
    closer to the reference than VTK at sample distance 1 (what the full suite measures at every scale)."""
    problems = []
    by_renderer = {}
    for r in rows:
        by_renderer.setdefault(r["renderer"], []).append(r)
        if not (r["ms"] > 0 and np.isfinite(r["ms"]) and np.isfinite(r["rmse"])):
            problems.append(f"{r['renderer']} {r['setting']}: time {r['ms']} ms, RMSE {r['rmse']}")
    for renderer in ("volcast", "vtk fixed-point", "vtk gpu"):
        if renderer not in by_renderer:
            problems.append(f"no {renderer} row")
    if not problems:
        volcast = min(r["rmse"] for r in by_renderer["volcast"] if r["setting"] == "step 1")
        vtk_best = min(r["rmse"] for name, rs in by_renderer.items() if name.startswith("vtk") for r in rs)
        if not volcast < vtk_best:
            problems.append(f"volcast at step 1 (RMSE {volcast:.3g}) is not closer to the reference than VTK "
                            f"({vtk_best:.3g})")
    for p in problems:
        print("compare-vtk --quick: " + p, file=sys.stderr)
    return 1 if problems else 0


def write_outputs(rows, out, orbit):
    fields = ["scene", "renderer", "setting", "ms", "dispatch_ms", "rmse", "max", "estimate", "step"]
    with open(os.path.join(out, "compare-vtk.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    with open(os.path.join(out, "compare-vtk.md"), "w") as md:
        for scene in scenes:
            md.write(f"\n### {scene}\n\n| renderer | setting | ms per frame | RGBA RMSE | max | volcast's estimate |\n"
                     "|---|---|---|---|---|---|\n")
            for r in rows:
                if r["scene"] != scene:
                    continue
                estimate = f"{r['estimate']:.2g}" if r["estimate"] is not None else ""
                md.write(f"| {r['renderer']} | {r['setting']} | {r['ms']:.1f} | {r['rmse']:.2g} | {r['max']:.2g} | "
                         f"{estimate} |\n")
        if orbit:
            md.write("\n### 36-frame head orbit (head-dvr), whole job to PNG frames\n\n| job | seconds |\n|---|---|\n")
            for label, seconds in orbit.items():
                md.write(f"| {label} | {seconds:.2f} |\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.6 * len(scenes), 4.2), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        series = {}
        for r in rows:
            if r["scene"] == scene:
                kind = r["renderer"] + (" (tolerance)" if r["setting"].startswith("tolerance")
                                        else " (adaptive steps)" if r["setting"].startswith("adaptive") else "")
                series.setdefault(kind, []).append(r)
        for kind, pts in series.items():
            ax.loglog([p["ms"] for p in pts], [max(p["rmse"], 1e-7) for p in pts],
                      "o-" if kind.startswith("volcast") else "s--", label=kind)
            for p in pts:
                ax.annotate(p["setting"].split()[-1], (p["ms"], max(p["rmse"], 1e-7)), fontsize=7, alpha=0.7)
        ax.set_title(scene)
        ax.set_xlabel("ms per frame (median)")
        ax.set_ylabel("RGBA RMSE against the exact integral")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "compare-vtk.png"), dpi=100)
    print(f"wrote {out}/compare-vtk.md, .csv and .png")


if __name__ == "__main__":
    sys.exit(main())
