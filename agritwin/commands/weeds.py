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
    t = wsub.add_parser("train", help="rebuild the shipped classifier from rendered, labelled weeds")
    t.add_argument("--out", type=Path, default=None, help="parameter file to write (default: the shipped one)")
    t.add_argument("--train-seeds", type=cli_args.count, default=40, help="number of training fields (seeds 0..N-1)")
    t.add_argument("--test-seeds", type=cli_args.count, default=20, help="number of held-out fields (seeds 1000..)")
    t.set_defaults(func=_train)
    tb = wsub.add_parser("table", help="classification rate per filter scale a–e × line angle (paper Tables 1–2)")
    tb.add_argument("--out", type=Path, default=None, help="also write the table as Markdown")
    tb.add_argument("--train-seeds", type=cli_args.count, default=40)
    tb.add_argument("--test-seeds", type=cli_args.count, default=20)
    tb.set_defaults(func=_table)
    c = wsub.add_parser("classify", help="classify photos of single plants as broad or narrow")
    c.add_argument("images", type=Path, nargs="+", metavar="IMAGE")
    c.add_argument("--json", action="store_true", help="print JSON instead of text")
    c.set_defaults(func=_classify)


def _train_params(args):
    from agritwin.perception.weeds.training import TrainParams

    if args.train_seeds < 1 or args.test_seeds < 1:
        raise WeedsError("--train-seeds and --test-seeds must be at least 1")
    return TrainParams(train_seeds=tuple(range(args.train_seeds)),
                       test_seeds=tuple(range(1000, 1000 + args.test_seeds)))


def _train(args) -> int:
    from agritwin.perception.weeds.classifier import save_classifier
    from agritwin.perception.weeds.training import train
    from agritwin.perception.weeds.unit import PARAMS_FILE, WeedParams

    if args.out is not None:
        cli_args.check_output_file(args.out, what="--out")  # before minutes of training, not after
    clf, report = train(WeedParams(), _train_params(args))
    out = args.out or PARAMS_FILE
    try:
        save_classifier(clf, out, meta=report)
    except OSError as exc:
        raise WeedsError(f"{out}: cannot write ({exc.strerror})") from exc
    print(f"trained on {report['train_patches']} rendered weeds ({report['train_narrow']} narrow); held-out "
          f"{report['test_patches']}: balanced accuracy {report['test_balanced_accuracy']:.3f} -> {out}")
    if args.out is None:
        # The camera-frame classifier of detect_weeds is trained on whole rendered frames' blobs.
        from agritwin.perception.weeds.frame_training import FRAME_PARAMS_FILE, train_and_save

        frame_report = train_and_save()
        print(f"camera-frame classifier: {frame_report} -> {FRAME_PARAMS_FILE}")
    return 0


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

    results = []
    for path in args.images:
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise WeedsError(f"{path}: cannot read the image")
        results.append({"image": str(path), "class": classify_patch(bgr[..., ::-1].copy())})
    if args.json:
        print(json.dumps(results))
    else:
        for r in results:
            print(f"{r['image']}: {r['class'] or 'no vegetation'}")
    return 0
