"""dlppf's Python side: detector training (compact CNN -> ONNX, torchvision Mask R-CNN), the paper's
client workflow, plots. Run with Debian's python3 (Debian's torch lives there)."""
