"""``drake-grasp``: argument parsing and the one place user errors become ``error: ...`` and exit 2."""

from __future__ import annotations

import argparse
import errno
import inspect
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from drake_grasp import __version__
from drake_grasp.catalogue import ARMS, OBJECTS, RECTANGLE_METHOD, perception_methods
from drake_grasp.errors import UserError
from drake_grasp.learning.devices import DEVICES
from drake_grasp.pipelines.registry import names as pipeline_names
from drake_grasp.trials.experiment import SENSING


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        print(f"error: {self.prog}: {message}", file=sys.stderr)
        raise SystemExit(2)


def _out(args: argparse.Namespace, command: str) -> Path:
    return Path(args.out) if args.out else Path("out") / command


def _given_options(function: Callable, what: str, **given) -> dict:
    """The options given on the command line (not None), each of which ``function`` must take: one it lacks is a
    user error naming ``what`` (the pipeline's command)."""
    takes = inspect.signature(function).parameters
    options = {k: v for k, v in given.items() if v is not None}
    for name in options:
        if name not in takes:
            raise UserError(f"--{name}: {what} has no such option")
    return options


def cmd_scene(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.commands.scene import run_scene, scene_report

    started = time.perf_counter()
    out = _out(args, "scene")
    meshcat = _live_meshcat(args.meshcat_host) if args.meshcat else None
    result = run_scene(args.scenario, frames_dir=out / "frames", recording=out / "recording.html",
                       duration=args.duration, meshcat=meshcat)
    fields, body = scene_report(args.scenario, args.duration, result)
    write_report(out, "scene", None, started, fields, body)
    print(out / "report.json")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.commands.demo import run_demo

    started = time.perf_counter()
    out = _out(args, "demo")
    meshcat = _live_meshcat(args.meshcat_host) if args.meshcat else None
    fields, body = run_demo(args.pipeline, out, trials=args.trials, seed=args.seed, meshcat=meshcat, workers=args.workers,
                            backend=args.backend, resume=args.resume, sensing=args.sensing)
    write_report(out, "demo", args.seed, started, fields, body)
    print(out / "report.md")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.commands.bench import run_bench

    started = time.perf_counter()
    out = _out(args, "bench")
    fields, body = run_bench(args.suite, duration=args.duration, campaign_trials=args.campaign_trials,
                             campaign_workers=args.campaign_workers, out=out)
    write_report(out, "bench", None, started, fields, body)
    print(body)
    return 0


def cmd_eval_pose(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.commands.eval_pose import run_eval_pose

    started = time.perf_counter()
    out = _out(args, "eval-pose")
    objects = [args.object] if args.object else None
    fields, body = run_eval_pose(args.method, out, trials=args.trials, seed=args.seed, objects=objects,
                                 texture=args.texture, size=tuple(args.size) if args.size else None,
                                 depth_noise=args.depth_noise, annotated_frames=args.frames)
    write_report(out, "eval-pose", args.seed, started, fields, body)
    print(body)
    return 0


def cmd_perceive(args: argparse.Namespace) -> int:
    import json

    from drake_grasp.campaigns.report import write_report
    from drake_grasp.commands.perceive import run_perceive

    started = time.perf_counter()
    result = run_perceive(args.method, rgb=Path(args.rgb), depth=Path(args.depth), camera=Path(args.camera),
                          object_name=args.object, texture=args.texture,
                          size=tuple(args.size) if args.size else None,
                          checkpoint=Path(args.checkpoint) if args.checkpoint else None,
                          annotate_to=Path(args.annotate) if args.annotate else None)
    print(json.dumps(result))
    if args.out:
        write_report(Path(args.out), "perceive", None, started, {"method": args.method, **result},
                     f"```json\n{json.dumps(result, indent=2)}\n```\n")
    return 0


def cmd_teach(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.grasping.taught import default_grasp_path, save_taught_grasp
    from drake_grasp.grasping.transforms import homogeneous
    from drake_grasp.pipelines.trained_grasp.teach import InteractiveTeacher, teach

    if args.timeout is not None and not args.interactive:
        raise UserError("--timeout applies to --interactive only")
    if args.timeout is not None and args.timeout <= 0:
        raise UserError(f"--timeout must be positive (got {args.timeout:g})")
    started = time.perf_counter()
    out = _out(args, "teach")
    if args.interactive:
        teacher = InteractiveTeacher(args.object, args.grasp, args.arm, _live_meshcat(args.meshcat_host), seed=args.seed)
        print("Jog the wrist with the sliders, then press 'Record grasp' ('Snap to demonstration' goes to the "
              "demonstrated grasp, 'Quit' leaves without recording).", flush=True)
        grasp = teacher.run(timeout_s=args.timeout)
        if grasp is None:
            print("teach: quit; no grasp recorded, nothing written", file=sys.stderr)
            return 0
    else:
        grasp = teach(args.object, args.grasp, args.arm, seed=args.seed)
    folder = Path(args.grasps) if args.grasps else out
    path = save_taught_grasp(grasp, default_grasp_path(folder, args.object, args.grasp, args.arm))
    fields = {"object": args.object, "grasp": args.grasp, "arm": args.arm, "file": str(path),
              "X_OG": homogeneous(grasp.X_OG).tolist(), "vision_method": grasp.vision_method}
    write_report(out, "teach", None, started, fields, f"Taught {args.object} {args.grasp} grasp, {args.arm} arm: "
                 f"`{path}` ({grasp.note}).\n")
    print(path)
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.commands.reproduce import run_reproduce, run_reproduce_all

    started = time.perf_counter()
    out = _out(args, f"reproduce-{args.pipeline}")
    if args.pipeline == "all":
        if args.dual_arm is not None or args.presentations != "paper" or args.test_lights is not None or \
                args.objects:
            raise UserError("reproduce all: --dual-arm and --presentations are trained-grasp's, --test-lights "
                            "pose-class's, --objects grasp-rectangle's; run it alone")
        fields, body = run_reproduce_all(out, trials=args.trials, seed=args.seed, resume=args.resume,
                                         workers=args.workers, backend=args.backend, report_only=args.report_only,
                                         sensing=args.sensing, device=args.device)
    else:
        fields, body = run_reproduce(args.pipeline, out, trials=args.trials, seed=args.seed, resume=args.resume,
                                     workers=args.workers, backend=args.backend, report_only=args.report_only,
                                     dual_arm=args.dual_arm, sensing=args.sensing, presentations=args.presentations,
                                     device=args.device,
                                     test_lights=Path(args.test_lights) if args.test_lights else None,
                                     objects=tuple(args.objects or ()))
    write_report(out, "reproduce", args.seed, started, fields, body)
    print(body)
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.trials.calibration import run_calibration

    started = time.perf_counter()
    out = _out(args, "calibrate")
    fields, body = run_calibration(args.scenario, args.camera, out, views=args.views, seed=args.seed,
                                   board_frame=args.board_frame, extrinsics=args.extrinsics, arm=args.arm)
    write_report(out, "calibrate", args.seed, started, fields, body)
    print(body)
    return 0


def cmd_dataset(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.pipelines.registry import pipeline

    run_dataset = pipeline(args.pipeline).load_dataset()
    started = time.perf_counter()
    out = _out(args, f"dataset-{args.pipeline}")
    options: dict = {"fit_dictionary": True} if args.fit_dictionary else {}
    if args.objects is not None:
        options["objects"] = args.objects
    if args.pipeline != "grasp-rectangle" and (args.families or args.no_paper_objects or args.camera_height
                                                 or args.focal):
        raise UserError(f"dataset {args.pipeline}: --families, --no-paper-objects, --camera-height and --focal "
                        "are grasp-rectangle's")
    if args.families:
        options["families"] = tuple(args.families)
    if args.no_paper_objects:
        options["paper_objects"] = False
    if (args.camera_height is None) != (args.focal is None):
        raise UserError("dataset: --camera-height and --focal come together")
    if args.camera_height is not None:
        from drake_grasp.pipelines.grasp_rectangle.dataset import DatasetCamera

        options["camera"] = DatasetCamera(args.camera_height, args.focal, args.tilt)
    if args.test_lights is not None:
        if args.pipeline != "pose-class":
            raise UserError(f"dataset {args.pipeline}: --test-lights is pose-class's")
        from drake_grasp.scenarios.illumination import read_light_set

        options["test_lights"] = read_light_set(args.test_lights)
    fields, body = run_dataset(out, args.seed, workers=args.workers, backend=args.backend, resume=args.resume,
                               limit=args.images, **options)
    write_report(out, "dataset", args.seed, started, fields, body)
    print(body)
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.pipelines.registry import pipeline

    learning = pipeline(args.pipeline).load_training()
    started = time.perf_counter()
    out = Path(args.out) if args.out else Path("out") / f"train-{args.pipeline}" / "model.pt"
    options = _given_options(learning.train, f"train {args.pipeline}", epochs=args.epochs, optimizer=args.optimizer,
                             lr=args.lr, batch=args.batch, arch=args.arch, split=args.split, threads=args.threads,
                             backbone=Path(args.backbone) if args.backbone else None, device=args.device)
    fields = learning.train([Path(d) for d in args.data], out, seed=args.seed, resume=args.resume, **options)
    write_report(out.parent, "train", args.seed, started, fields,
                 f"Trained on {', '.join(f'`{d}`' for d in args.data)}: {fields}\n\nCurves: `{out.with_suffix('.curves.png').name}`.\n")
    print(out)
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.pipelines.registry import pipeline

    learning = pipeline(args.pipeline).load_evaluation()
    started = time.perf_counter()
    out = _out(args, f"evaluate-{args.pipeline}")
    checkpoint = Path(args.checkpoint) if args.checkpoint else learning.SHIPPED
    options = _given_options(learning.evaluate, f"evaluate {args.pipeline}", split=args.split, device=args.device)
    fields = learning.evaluate(Path(args.data), checkpoint, plots=out / learning.PLOTS, **options)
    body = learning.summary(fields, checkpoint, Path(args.data))
    write_report(out, "evaluate", None, started, {"checkpoint": str(checkpoint), **fields}, body)
    print(body)
    return 0


def cmd_stream(args: argparse.Namespace) -> int:
    from drake_grasp.campaigns.report import write_report
    from drake_grasp.pipelines.grasp_rectangle.stream import LinkOptions, run_stream

    started = time.perf_counter()
    out = _out(args, "stream")
    options = LinkOptions(baud=args.baud, rate_hz=args.rate, ack_timeout=args.ack_timeout, retries=args.retries,
                          settle_s=args.settle)
    fields, body = run_stream(Path(args.trajectory), None if args.simulate else args.port, options)
    write_report(out, "stream", None, started, fields, body)
    if fields["failure"] is not None:
        raise UserError(f"--port {fields['failure']['message']} (report: {out / 'report.json'})")
    print(body)
    return 0


def _live_meshcat(host: str):
    from drake_grasp.visualization.meshcat import new_meshcat

    meshcat = new_meshcat(host)
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    return meshcat


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="drake-grasp", description="Three published grasping pipelines on one Drake station.")
    parser.add_argument("--version", action="version", version=f"drake-grasp {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    parser.add_argument("--meshcat-host", default="localhost", metavar="HOST",
                        help="where live Meshcat listens (default localhost: this machine only; '*': every interface)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def command(name: str, run: Callable[[argparse.Namespace], int], help: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help, description=help)
        p.add_argument("--out", help=f"output folder (default out/{name})")
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
        p.set_defaults(run=run)
        return p

    p = command("scene", cmd_scene, "simulate a scenario, save its camera frames, report.json and recording.html")
    p.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario")
    p.add_argument("--duration", type=float, default=0.5, help="simulated seconds (default 0.5)")
    p.add_argument("--meshcat", action="store_true", help="also serve live Meshcat and print its URL")

    def campaign_options(p: argparse.ArgumentParser, sensing: bool = True) -> None:
        p.add_argument("--workers", type=int, default=1,
                       help="trials run at once: processes (local) or actors (ray); default 1, in this process")
        p.add_argument("--backend", choices=["local", "ray"], default="local",
                       help="local processes, or a Ray cluster (RAY_ADDRESS, else a local one); default local")
        p.add_argument("--resume", action="store_true", help="keep the records in OUT/trials.jsonl, run the rest")
        if not sensing:
            return
        p.add_argument("--sensing", choices=SENSING, default="realistic",
                       help="realistic (sensor noise, camera pose from the robot's encoders; the default) or ideal "
                            "(rendered images and the true camera pose, for debugging)")

    p = command("demo", cmd_demo, "the main job on the embedded defaults")
    p.add_argument("--pipeline", choices=pipeline_names(), default=pipeline_names()[0])
    p.add_argument("--trials", type=int, default=None, help="grasp trials (default: the pipeline's demo, 3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--meshcat", action="store_true", help="also serve live Meshcat and print its URL")
    campaign_options(p)

    def device_option(p: argparse.ArgumentParser) -> None:
        p.add_argument("--device", choices=DEVICES, default="cpu",
                       help="where the learned models run: cpu (the default), cuda (mixed precision), or auto (a "
                            "GPU when torch sees one)")

    def pose_method_options(p: argparse.ArgumentParser, *extra_methods: str) -> None:
        p.add_argument("--method", required=True, choices=[*perception_methods(), *extra_methods])
        p.add_argument("--object", help=f"shipped object ({', '.join(o for o in OBJECTS if OBJECTS[o].method)})")
        p.add_argument("--texture", help="homography: a photograph of your planar object, registered as its cover")
        p.add_argument("--size", type=float, nargs=2, metavar=("W", "H"), help="--texture's size in metres")

    p = command("perceive", cmd_perceive, "run one perception method on recorded frames (a pose method, or "
                f"{RECTANGLE_METHOD}'s grasp rectangles); prints JSON")
    pose_method_options(p, RECTANGLE_METHOD)
    p.add_argument("--checkpoint", help=f"{RECTANGLE_METHOD}: the model (default: the shipped one)")
    p.add_argument("--rgb", required=True, help="colour image (PNG/JPEG)")
    p.add_argument("--depth", required=True, help="depth: 16-bit PNG in mm, float32 TIFF or .npy in metres")
    p.add_argument("--camera", required=True, help="CAMERA.yaml: width, height, fx, fy, cx, cy, optional skew, X_WC")
    p.add_argument("--annotate", help="write the frame with the detection drawn to this PNG")
    p.set_defaults(out=None)

    p = command("eval-pose", cmd_eval_pose, "pose estimation on rendered random scenes, scored against ground truth")
    pose_method_options(p)
    p.add_argument("--trials", type=int, default=50, help="trials per object (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--depth-noise", choices=["none", "kinect", "both"], default="none",
                   help="Kinect-like depth noise: none, kinect, or both (two rows per trial)")
    p.add_argument("--frames", type=int, default=4, help="annotated frames saved per object (default 4)")

    p = command("teach", cmd_teach, "record a taught grasp (object pose from vision, wrist pose from the robot)")
    p.add_argument("--object", required=True, help=", ".join(o for o in OBJECTS if OBJECTS[o].method))
    p.add_argument("--grasp", required=True, choices=["top", "side"])
    p.add_argument("--arm", required=True, choices=ARMS)
    p.add_argument("--interactive", action="store_true",
                   help="jog the wrist with Meshcat sliders and press 'Record grasp' (prints the Meshcat URL)")
    p.add_argument("--timeout", type=float, metavar="S", help="--interactive: give up after S seconds unrecorded")
    p.add_argument("--grasps", help="folder for the taught-grasp file (default: --out)")
    p.add_argument("--seed", type=int, default=0,
                   help="the teaching session's sensor noise (default 0; the encoders are the robot's own)")

    p = command("reproduce", cmd_reproduce, "a paper's experiment, its tables rebuilt from measurement ('all': each "
                "pipeline's in turn, into OUT/<pipeline>, and a table of their headline figures)")
    p.add_argument("pipeline", choices=[*pipeline_names(with_experiment=True), "all"])
    p.add_argument("--trials", type=int, default=None, help="run the first N trials of the design (default: all)")
    p.add_argument("--dual-arm", type=int, default=None, metavar="N",
                   help="trained-grasp: dual-arm trials after the design, reported apart (default: 5 with the "
                        "whole design, 0 with --trials or --presentations wide)")
    p.add_argument("--test-lights", metavar="FILE",
                   help="pose-class: a YAML file mapping each test light's name to a list of Drake LightParameters "
                        "(type, frame, intensity, direction, position, attenuation_values, color: {rgba: [...]}); they "
                        "replace the three shipped test lights")
    p.add_argument("--objects", nargs="+", metavar="FILE",
                   help="grasp-rectangle: a user's object files (SDFormat or URDF, one link each) to pick ten times "
                        "each in place of the paper's five, each dropped onto the bench in reach at a random yaw and "
                        "left to settle (rows named by the files' stems)")
    p.add_argument("--presentations", choices=["paper", "wide"], default="paper",
                   help="trained-grasp: the paper's presentations (default), or 'wide': the whole workspace in front "
                        "of the robot at any tilt, with a heat map of success (trials numbered from 1000)")
    p.add_argument("--seed", type=int, default=0)
    campaign_options(p)
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: rebuild the report from the records in OUT/trials.jsonl")
    device_option(p)

    p = command("calibrate", cmd_calibrate, "Zhang calibration of a scenario's camera from rendered checkerboard "
                "views; writes camera.yaml (the perceive --camera format) and a report against the truth")
    p.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario")
    p.add_argument("--camera", required=True, help="the scenario's camera to calibrate")
    p.add_argument("--views", type=int, default=30, help="board views for the intrinsics (default 30)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--board-frame", help="the frame the extrinsics board lies on (default table::top or bench::top)")
    p.add_argument("--extrinsics", choices=["hand-eye", "board"],
                   help="hand-eye: the scenario's robot shows a board held in its gripper (the default with a robot); "
                        "board: a board lying on the support at measured poses (the default without)")
    p.add_argument("--arm", help="the one arm of the robot that shows the board (default: each arm in turn)")

    p = command("dataset", cmd_dataset, "generate a rendered dataset (pose-class: the 44-class pose database)")
    p.add_argument("pipeline", choices=pipeline_names())
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--images", type=int, default=None, metavar="N",
                   help="pose-class: only N images spread over the design; grasp-rectangle: the dataset's size (default 3 a "
                        "shape)")
    p.add_argument("--test-lights", metavar="FILE",
                   help="pose-class: a YAML file mapping each test light's name to a list of Drake LightParameters "
                        "(type, frame, intensity, direction, position, attenuation_values, color: {rgba: [...]}); they "
                        "replace the three shipped test lights")
    p.add_argument("--fit-dictionary", action="store_true",
                   help="pose-class: fit a colour dictionary from the seed's renders (default: the shipped one)")
    p.add_argument("--objects", type=int, default=None, metavar="N",
                   help="grasp-rectangle: procedurally varied shapes to draw the scenes from (default 240)")
    p.add_argument("--families", nargs="+", metavar="FAMILY",
                   help="grasp-rectangle: the shape families to draw them from (default all ten: box cylinder disc "
                        "capsule ellipsoid screwdriver tee ell ring dumbbell)")
    p.add_argument("--no-paper-objects", action="store_true",
                   help="grasp-rectangle: leave the paper's five objects out (a training set for Table III)")
    p.add_argument("--camera-height", type=float, metavar="M",
                   help="grasp-rectangle: render through a camera this high over the presented area (with --focal "
                        "and --tilt) instead of the bench's overhead one")
    p.add_argument("--focal", type=float, metavar="PX", help="grasp-rectangle: that camera's focal length")
    p.add_argument("--tilt", type=float, default=0.0, metavar="DEG",
                   help="grasp-rectangle: that camera's tilt from straight down (default 0)")
    campaign_options(p, sensing=False)

    p = command("train", cmd_train, "train a pipeline's model on a dataset (pose-class: the MPCNN)")
    p.add_argument("pipeline", choices=pipeline_names())
    p.add_argument("--data", required=True, nargs="+", metavar="DIR",
                   help="the dataset folder (drake-grasp dataset); several: their train splits pooled")
    p.add_argument("--epochs", type=int, help="(default: pose-class 150, grasp-rectangle 40 compact, 50 vgg16, "
                                              "30 resnet50; the learning rate decays along a cosine)")
    p.add_argument("--optimizer", choices=["sgd", "adam"],
                   help="adam (AdamW's weight decay; pose-class's and compact's default) or sgd (the papers', "
                        "momentum 0.9; vgg16's and resnet50's default)")
    p.add_argument("--lr", type=float, help="initial learning rate (default: pose-class 0.001, compact 0.002, "
                                            "vgg16 and resnet50 0.0001)")
    p.add_argument("--batch", type=int, help="images a step (default: pose-class 32, compact 16, vgg16 and "
                                             "resnet50 64)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--resume", action="store_true", help="go on from the checkpoint at --out")
    p.add_argument("--arch", help="the model (pose-class: mpcnn; grasp-rectangle: compact, the default, vgg16, "
                                  "resnet50)")
    p.add_argument("--split", choices=["image", "object"],
                   help="grasp-rectangle: train on the train side of the image-wise or object-wise split "
                        "(default object)")
    p.add_argument("--backbone", metavar="STATE_DICT",
                   help="grasp-rectangle vgg16/resnet50: a torchvision-style pretrained state_dict for the backbone")
    p.add_argument("--threads", type=int, help="grasp-rectangle: torch threads (default torch's; on a machine "
                                               "busy with other work 1 is several times faster)")
    device_option(p)
    p.set_defaults(out=None)

    p = command("evaluate", cmd_evaluate, "score a model on a dataset's test splits (pose-class: Table I)")
    p.add_argument("pipeline", choices=pipeline_names())
    p.add_argument("--data", required=True, help="the dataset folder (drake-grasp dataset)")
    p.add_argument("--checkpoint", help="the model (default: the shipped one)")
    p.add_argument("--split", choices=["image", "object", "all"],
                   help="grasp-rectangle: score the test side of the image-wise or object-wise split, or all the "
                        "images (a folder none of the model's training came from); default: each")
    device_option(p)

    p = command("stream", cmd_stream, "replay a planned 5-DOF joint trajectory to the arm's microcontroller over the "
                "serial link (framed, checksummed, acknowledged), or to a simulated one")
    p.add_argument("--trajectory", required=True, metavar="FILE",
                   help='JSON: {"joints": [names], "times": [s], "positions": [[rad, ...], ...]}')
    target = p.add_mutually_exclusive_group(required=True)
    target.add_argument("--port", metavar="URL", help="serial port: /dev/ttyUSB0, /dev/pts/N, any pyserial URL")
    target.add_argument("--simulate", action="store_true", help="stream to a simulated microcontroller (a pty pair)")
    p.add_argument("--baud", type=int, default=9600, help="(default 9600, the paper's)")
    p.add_argument("--rate", type=float, default=20.0, metavar="HZ", help="samples sent a second (default 20)")
    p.add_argument("--ack-timeout", type=float, default=0.1, metavar="S", help="wait for each ACK (default 0.1)")
    p.add_argument("--retries", type=int, default=3, help="resends of an unacknowledged frame (default 3)")
    p.add_argument("--settle", type=float, default=0.0, metavar="S",
                   help="wait after opening the port (an Arduino resets when its port opens: 2); default 0")

    p = command("bench", cmd_bench, "performance benchmarks: real-time factor of each station (cameras on vs off), "
                "campaign trials a minute against worker count, pose-class's perception, grasp-rectangle's compact "
                "model against a GR-ConvNet-sized network")
    p.add_argument("--suite", choices=["all", "stations", "trials", "campaign", "pose-class", "grasp-rectangle"], default="all",
                   help="which (default all)")
    p.add_argument("--duration", type=float, default=2.0, help="simulated seconds per station (default 2)")
    p.add_argument("--campaign-trials", type=int, default=4,
                   help="trials per pipeline (trials suite) and of `reproduce trained-grasp` per worker count (campaign suite); default 4")
    p.add_argument("--campaign-workers", type=int, nargs="+", default=[1, 2], metavar="K",
                   help="worker counts to compare, the first the baseline (default 1 2)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version, or a usage error already reported in one line
        return int(e.code or 0)
    try:
        return args.run(args)
    except UserError as e:
        if args.debug:
            traceback.print_exc()
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        if e.errno not in (errno.ENOSPC, errno.EDQUOT):
            raise
        if args.debug:
            traceback.print_exc()
        print(f"error: {e.filename or 'a file'}: no space left on the device (files already written are as they "
              "were; free some and rerun, with --resume where the command has it)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
