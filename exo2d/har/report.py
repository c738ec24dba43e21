"""Reports of a HAR evaluation: Markdown tables (Tables 1 and 2) and the report folder."""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Dict, List, Sequence

from .evaluation import Evaluation
from .figures import confusion_figure, learning_curve_figure
from .model import HARModel
from .recordings import PathLike
from .windows import Windows


def sweep_table(rows: Sequence[Dict[str, float]]) -> str:
    """The window sweep as a Markdown table (the HAR paper's Table 2, with CV, per-window time and, if measured,
    the streaming label delay)."""
    streamed = all("median_delay_s" in r for r in rows)
    head = ("| window (samples) | seconds | test accuracy | CV accuracy | test windows | processing (s) "
            "| per window (ms) |")
    if streamed:
        head += " streaming accuracy | label delay (s) |"
    lines = [head, "|---" * head.count(" |") + "|"]
    for r in rows:
        line = (f"| {r['window']} | {r['seconds']:.2f} | {r['accuracy']:.3f} | {r['cv_mean']:.3f} +- {r['cv_std']:.3f} "
                f"| {r['test_windows']} | {r['processing_s']:.4f} +- {r['processing_std_s']:.4f} | "
                f"{r['ms_per_window']:.3f} |")
        if streamed:
            delay = r["median_delay_s"]
            delay_text = "never" if delay is None or delay == math.inf else f"{delay:.2f}"
            if r["missed"]:
                delay_text += f" ({r['missed']} of {r['transitions']} changes missed)"
            line += f" {r['streaming_accuracy']:.3f} | {delay_text} |"
        lines.append(line)
    return "\n".join(lines)


def evaluation_table(result: Evaluation) -> str:
    """Per-class precision, recall and F1 as a Markdown table (the HAR paper's Table 1)."""
    lines = ["| activity | precision | recall | F1 | windows |", "|---|---|---|---|---|"]
    for label in result.labels:
        s = result.per_class[label]
        lines.append(f"| {label} | {s['precision']:.3f} | {s['recall']:.3f} | {s['f1']:.3f} | {s['support']} |")
    return "\n".join(lines)


def write_report(folder: PathLike, windows: Windows, model: HARModel, result: Evaluation, split: str,
                 seed: int = 0) -> List[Path]:
    """Write ``confusion_matrix.png``, ``learning_curve.png``, ``metrics.json`` and ``report.md`` to ``folder``."""
    import json

    from ..outputs import write_text

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = [
        confusion_figure(result, folder / "confusion_matrix.png",
                         title=f"{model.classifier}, {split} split: accuracy {result.accuracy:.3f}"),
        learning_curve_figure(windows, folder / "learning_curve.png", model, split, seed),
    ]
    metrics = folder / "metrics.json"
    write_text(metrics, json.dumps({"classifier": model.classifier, "windows": asdict(model.windows),
                                    **result.to_dict()}, indent=2))
    cv = ""
    if result.cv_mean is not None:
        cv = f"{result.cv_folds}-fold CV accuracy: {result.cv_mean:.3f} +- {result.cv_std:.3f}"
    report = folder / "report.md"
    write_text(report, "\n".join([
        f"# HAR report: {model.classifier}, {split} split",
        "",
        f"{len(windows)} windows of {model.windows.window} samples ({model.windows.seconds:.2f} s) at "
        f"{model.windows.rate_hz:g} Hz, {model.windows.overlap:.0%} overlap; "
        f"{result.n_train} training and {result.n_test} test windows.",
        "",
        f"Test accuracy: {result.accuracy:.3f}. {cv}",
        "",
        evaluation_table(result),
        "",
        "![confusion matrix](confusion_matrix.png)",
        "",
        "![learning curve](learning_curve.png)",
        "",
    ]))
    return written + [metrics, report]
