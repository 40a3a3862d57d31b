"""Registers dlppf datasets with bop_toolkit's dataset_params when Python starts, so that bop_toolkit's
scripts run on them unmodified (docs/bop_toolkit.md).

bop_toolkit's dataset_params.get_model_params / get_split_params know only BOP's own datasets. With this
folder first on PYTHONPATH (bop_toolkit's root after it) and DLPPF_BOP_DATASETS naming dataset folders under
bop_toolkit's datasets path (BOP_PATH), comma-separated, every Python process (the scripts
eval_bop19_pose.py starts as subprocesses too) answers for those names from the dataset's own files, and
delegates every other name to bop_toolkit's functions:

    PYTHONPATH=/path/to/dlppf/tools/bop_toolkit:/path/to/bop_toolkit BOP_PATH=/data DLPPF_BOP_DATASETS=tt \
        python3 /path/to/bop_toolkit/scripts/eval_calc_errors.py --error_type=mssd ...

A dlppf dataset DIR = BOP_PATH/NAME holds models/ and models_eval/ (each with models_info.json), splits
test_<type> (test_top, test_hand200, ...: bop_toolkit's split "test" with split type "<type>", as a results
file named METHOD_NAME-test-<type>.csv says) of scenes 000ID/, and camera_<type>.json per split. The entry:
obj_ids are models_info.json's ids, symmetric_obj_ids those with symmetries_discrete or
symmetries_continuous, scene_ids the split's scene folders, im_size camera_<type>.json's (width, height),
depth/azimuth/elevation ranges None (they matter only for rendering training images).

inout imports pypng and imageio's v2 API, which Debian 12's python3 lacks; where they do not import, empty
stand-ins are put in their place. The errors mssd, mspd, add, adi, re, te and the scoring never read an
image; vsd (the depth image, and a renderer) and the image helpers then fail with a clear message.
"""
import json
import os
import sys
import types

_NAMES = [n for n in os.environ.get("DLPPF_BOP_DATASETS", "").split(",") if n]


def _stand_in(name, what):
    module = types.ModuleType(name)
    module.__dlppf_stand_in__ = True

    def missing(attr):
        if attr.startswith("__"):
            raise AttributeError(attr)
        raise ImportError(f"{name}.{attr}: {what} is not installed (dlppf's sitecustomize put an empty stand-in "
                          "in its place; only bop_toolkit's image readers and writers need it)")

    module.__getattr__ = missing
    return module


def _install_stand_ins():
    try:
        import png  # noqa: F401
    except ImportError:
        sys.modules["png"] = _stand_in("png", "pypng")
    try:
        import imageio.v2  # noqa: F401
    except ImportError:
        for key in [k for k in sys.modules if k == "imageio" or k.startswith("imageio.")]:
            del sys.modules[key]
        top, v2 = _stand_in("imageio", "imageio (v2 API)"), _stand_in("imageio.v2", "imageio (v2 API)")
        top.v2 = v2
        sys.modules["imageio"], sys.modules["imageio.v2"] = top, v2


def _split_folder(split, split_type):
    return split + ("_" + split_type if split_type else "")


def _register(names):
    from os.path import join

    from bop_toolkit_lib import dataset_params

    bop_model_params, bop_split_params = dataset_params.get_model_params, dataset_params.get_split_params

    def get_model_params(datasets_path, dataset_name, model_type=None):
        if dataset_name not in names:
            return bop_model_params(datasets_path, dataset_name, model_type)
        models_path = join(datasets_path, dataset_name, "models" + ("_" + model_type if model_type else ""))
        with open(join(models_path, "models_info.json")) as f:
            info = json.load(f)
        obj_ids = sorted(int(k) for k in info)
        return {
            "obj_ids": obj_ids,
            "symmetric_obj_ids": [o for o in obj_ids if info[str(o)].get("symmetries_discrete")
                                  or info[str(o)].get("symmetries_continuous")],
            "model_tpath": join(models_path, "obj_{obj_id:06d}.ply"),
            "models_info_path": join(models_path, "models_info.json"),
        }

    def get_split_params(datasets_path, dataset_name, split, split_type=None):
        if dataset_name not in names:
            return bop_split_params(datasets_path, dataset_name, split, split_type)
        base_path = join(datasets_path, dataset_name)
        split_path = join(base_path, _split_folder(split, split_type))
        camera_path = join(base_path, f"camera_{split_type}.json" if split_type else "camera.json")
        with open(camera_path) as f:
            camera = json.load(f)
        scene = join(split_path, "{scene_id:06d}")
        return {
            "name": dataset_name,
            "split": split,
            "split_type": split_type,
            "base_path": base_path,
            "depth_range": None,
            "azimuth_range": None,
            "elev_range": None,
            "im_modalities": ["rgb", "depth"],
            "eval_sensor": None,
            "eval_modality": None,
            "scene_ids": sorted(int(d) for d in os.listdir(split_path)
                                if d.isdigit() and os.path.isdir(join(split_path, d))),
            "im_size": (int(camera["width"]), int(camera["height"])),
            "split_path": split_path,
            "supported_error_types": ["ad", "add", "adi", "vsd", "mssd", "mspd", "cus", "proj"],
            "gray_tpath": join(scene, "gray", "{im_id:06d}.png"),
            "rgb_tpath": join(scene, "rgb", "{im_id:06d}.png"),
            "depth_tpath": join(scene, "depth", "{im_id:06d}.png"),
            "scene_camera_tpath": join(scene, "scene_camera.json"),
            "scene_gt_tpath": join(scene, "scene_gt.json"),
            "scene_gt_info_tpath": join(scene, "scene_gt_info.json"),
            "scene_gt_coco_tpath": join(scene, "scene_gt_coco.json"),
            "mask_tpath": join(scene, "mask", "{im_id:06d}_{gt_id:06d}.png"),
            "mask_visib_tpath": join(scene, "mask_visib", "{im_id:06d}_{gt_id:06d}.png"),
        }

    def get_camera_params(datasets_path, dataset_name, cam_type=None):
        if dataset_name not in names:
            return bop_camera_params(datasets_path, dataset_name, cam_type)
        from bop_toolkit_lib import inout
        path = join(datasets_path, dataset_name, f"camera_{cam_type}.json" if cam_type else "camera.json")
        return {"cam_params_path": path, **inout.load_cam_params(path)}

    bop_camera_params = dataset_params.get_camera_params
    dataset_params.get_model_params = get_model_params
    dataset_params.get_split_params = get_split_params
    dataset_params.get_camera_params = get_camera_params


if _NAMES:
    _install_stand_ins()
    _register(_NAMES)
