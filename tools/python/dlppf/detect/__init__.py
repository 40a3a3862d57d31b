"""The 2D detector of Le et al. (Sections 3.1, 4.1): training data from `dlppf simulate detector-train`
(BOP train_pbr), a compact bottom-up CNN exported to ONNX for the C++ pipeline, BOP detections."""
