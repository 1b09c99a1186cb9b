"""`agritwin weeds train|table|classify`: the weed unit's classifier, the paper's scale × angle experiment, and
classifying plant photos."""

from __future__ import annotations

import json
from pathlib import Path

from agritwin.errors import AgritwinError
from agritwin import cli_args


class WeedsError(AgritwinError):
    """A bad image or output path for `agritwin weeds`."""


def register(sub) -> None:
    p = sub.add_parser("weeds", help="weed unit: train the classifier, the scale × angle table, classify photos")
    wsub = p.add_subparsers(dest="weeds_command", metavar="SUBCOMMAND")
    wsub.required = True
    t = wsub.add_parser("train", help="train a weed model on rendered weeds, real photos or both")
    t.add_argument("--source", choices=("rendered", "real", "both"), default="both",
                   help="training data (default both); real photos come from AGRITWIN_DATASETS/seedlings-train")
    t.add_argument("--kind", choices=("patch", "frame"), default="patch",
                   help="patch: classify_patch's model; frame: detect_weeds' (rendered frame blobs only)")
    t.add_argument("--out", type=Path, default=None, help="model file to write")
    t.add_argument("--install", action="store_true", help="also replace the shipped model of this kind")
    t.add_argument("--datasets", type=Path, default=None, help="data-set folder (default: AGRITWIN_DATASETS)")
    t.add_argument("--train-seeds", type=cli_args.count, default=40,
                   help="number of rendered training seeds (0..N-1)")
    t.add_argument("--test-seeds", type=cli_args.count, default=20, help="number of rendered held-out seeds (1000..)")
    t.add_argument("--folds", type=cli_args.count, default=5, help="outer cross-validation folds on the photos")
    t.add_argument("--cv-seed", type=int, default=0, help="seed of the cross-validation folds")
    t.set_defaults(func=_train)
    tb = wsub.add_parser("table", help="classification rate per filter scale a–e × line angle (paper Tables 1–2)")
    tb.add_argument("--out", type=Path, default=None, help="also write the table as Markdown")
    tb.add_argument("--train-seeds", type=cli_args.count, default=40)
    tb.add_argument("--test-seeds", type=cli_args.count, default=20)
    tb.set_defaults(func=_table)
    c = wsub.add_parser("classify", help="classify photos of single plants as broad or narrow")
    c.add_argument("images", type=Path, nargs="+", metavar="IMAGE")
    c.add_argument("--model", type=Path, default=None, help="patch model file (default: the shipped one)")
    c.add_argument("--json", action="store_true", help="print JSON instead of text")
    c.set_defaults(func=_classify)


def _train_params(args):
    from agritwin.perception.weeds.training import TrainParams

    if args.train_seeds < 1 or args.test_seeds < 1:
        raise WeedsError("--train-seeds and --test-seeds must be at least 1")
    return TrainParams(train_seeds=tuple(range(args.train_seeds)),
                       test_seeds=tuple(range(1000, 1000 + args.test_seeds)))


def _train(args) -> int:
    from agritwin.perception.weeds.model import load_model, save_model
    from agritwin.perception.weeds.unit import FRAME_PARAMS_FILE, PARAMS_FILE

    shipped = PARAMS_FILE if args.kind == "patch" else FRAME_PARAMS_FILE
    if args.out is None and not args.install:
        raise WeedsError("give --out MODEL (and --install to also replace the shipped model)")
    if args.out is not None:
        cli_args.check_output_file(args.out, what="--out")  # before minutes of training, not after
        if args.out.resolve() == shipped.resolve() and not args.install:
            raise WeedsError(f"{args.out} is the shipped model: add --install to replace it")
    if args.folds < 2:
        raise WeedsError("--folds must be at least 2")
    if args.kind == "frame":
        if args.source != "rendered":
            raise WeedsError("the frame model is trained on rendered frames only: use --source rendered")
        model = _train_frame(args)
    else:
        model = _train_patch(args)
    targets = [p for p in (args.out, shipped if args.install else None) if p is not None]
    for out in dict.fromkeys(targets):
        try:
            save_model(model, out)
        except OSError as exc:
            raise WeedsError(f"{out}: cannot write ({exc.strerror})") from exc
        load_model(out)  # what was written reads back
    held = model.meta.get("held_out", {})
    print(f"{args.kind} model from {args.source}: " + json.dumps(held) + " -> " + ", ".join(map(str, targets)))
    return 0


def _train_patch(args):
    from agritwin.perception.weeds.photo_training import PhotoTrainParams, datasets_dir, train_model
    from agritwin.perception.weeds.unit import WeedParams

    root = (args.datasets or datasets_dir()) / "seedlings-train"
    params = PhotoTrainParams(folds=args.folds, seed=args.cv_seed, **_seed_ranges(args))
    try:
        return train_model(args.source, weed_params=WeedParams(), params=params, photos_root=root)
    except FileNotFoundError as exc:
        raise WeedsError(str(exc)) from exc


def _train_frame(args):
    from agritwin.perception.weeds.frame_training import FrameTrainParams, train_frame_classifier
    from agritwin.perception.weeds.model import WeedModel
    from agritwin.perception.weeds.unit import WeedParams

    p = WeedParams()
    clf, report = train_frame_classifier(FrameTrainParams(**_seed_ranges(args)), regions=p.regions,
                                         features=p.frame)
    return WeedModel("frame", clf, {"source": "rendered", "trained_on": "rendered frame blobs", **report})


def _seed_ranges(args) -> dict:
    if args.train_seeds < 1 or args.test_seeds < 1:
        raise WeedsError("--train-seeds and --test-seeds must be at least 1")
    return {"train_seeds": tuple(range(args.train_seeds)), "test_seeds": tuple(range(1000, 1000 + args.test_seeds))}


def _table(args) -> int:
    from agritwin.perception.weeds.training import scale_angle_table, table_markdown
    from agritwin.perception.weeds.unit import WeedParams

    if args.out:
        cli_args.check_output_file(args.out, what="--out")
    table, info = scale_angle_table(WeedParams(), _train_params(args))
    text = table_markdown(table, info)
    print(text, end="")
    if args.out:
        try:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(text)
        except OSError as exc:
            raise WeedsError(f"{args.out}: cannot write ({exc.strerror})") from exc
        print(f"-> {args.out}")
    return 0


def _classify(args) -> int:
    import cv2

    from agritwin.perception.weeds import classify_patch
    from agritwin.perception.weeds.model import load_model
    from agritwin.perception.weeds.unit import default_model

    model = load_model(args.model) if args.model is not None else default_model()
    results = []
    for path in args.images:
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise WeedsError(f"{path}: cannot read the image")
        results.append({"image": str(path), "class": classify_patch(bgr[..., ::-1].copy(), model)})
    if args.json:
        print(json.dumps(results))
    else:
        for r in results:
            print(f"{r['image']}: {r['class'] or 'no vegetation'}")
    return 0
