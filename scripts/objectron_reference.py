"""Reference outputs of MediaPipe's Objectron 3D-landmark networks, by the TFLite interpreter.

Writes tests/fixtures/objectron_reference.json: for each of the four models, its 18 landmark
values and object flag on one fixed input (scikit-image's `chelsea`, resized to 224x224 with
cv2.INTER_AREA, RGB scaled to [-1, 1]). tests/models/test_objectron_weights.py checks that
catpose's torch port (catpose.models.objectron_weights.ObjectronLandmarkNet) reproduces them.

Needs a python with numpy, opencv, scikit-image and ai-edge-litert (the TFLite interpreter; not a
catpose dependency), e.g.:
    python3.11 -m venv /tmp/litert && /tmp/litert/bin/pip install ai-edge-litert opencv-python-headless scikit-image
    /tmp/litert/bin/python scripts/objectron_reference.py .venv-mediapipe/lib/python3.11/site-packages/mediapipe/modules/objectron
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np
import skimage.data
from ai_edge_litert.interpreter import Interpreter

MODELS = ("sneakers", "chair", "cup", "camera")


def reference_input() -> np.ndarray:
    """(1, 224, 224, 3) float32 in [-1, 1]."""
    img = cv2.resize(skimage.data.chelsea(), (224, 224), interpolation=cv2.INTER_AREA)
    return (img.astype(np.float32) / 127.5 - 1.0)[None]


def main(model_dir: str, out: str = "tests/fixtures/objectron_reference.json") -> None:
    x = reference_input()
    result = {"input": "skimage.data.chelsea() -> cv2.resize 224x224 INTER_AREA -> /127.5 - 1",
              "interpreter": "ai_edge_litert", "models": {}}
    for name in MODELS:
        it = Interpreter(model_path=str(Path(model_dir) / f"object_detection_3d_{name}.tflite"))
        it.allocate_tensors()
        it.set_tensor(it.get_input_details()[0]["index"], x)
        it.invoke()
        outs = {d["name"]: it.get_tensor(d["index"]).ravel().tolist() for d in it.get_output_details()}
        result["models"][name] = {"landmarks": outs["Identity_1"], "objectflag": outs["Identity"][0]}
        print(name, "object flag", outs["Identity"][0])
    Path(out).write_text(json.dumps(result, indent=1) + "\n")
    print("wrote", out)


if __name__ == "__main__":
    main(*sys.argv[1:])
