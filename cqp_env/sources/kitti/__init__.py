"""Strict readers of the KITTI raw-drive and 3D-object layouts, yielding `Frame`s.

Every malformed or missing input raises `KittiFormatError` naming the file (and the key or field),
so that a truncated download or a stray file is reported where it is, not as a shape error later.
"""
from cqp_env.sources.kitti.calibration import (
    CAM_TO_CAM_KEYS,
    IMU_TO_VELO_KEYS,
    OBJECT_CALIB_KEYS,
    VELO_TO_CAM_KEYS,
    read_calib_file,
    read_object_calibration,
    read_raw_calibration,
)
from cqp_env.sources.kitti.files import (
    KittiFormatError,
    read_image,
    read_label_image,
    read_point_labels,
    read_velodyne,
)
from cqp_env.sources.kitti.objects import (
    OBJECT_TYPES,
    ObjectDataset,
    ObjectLabel,
    read_object_labels,
    rect_to_velo,
    velo_to_rect,
)
from cqp_env.sources.kitti.oxts import EARTH_RADIUS, OXTS_FIELDS, mercator, oxts_pose, oxts_rotation, read_oxts
from cqp_env.sources.kitti.raw import DRIVE_NAME, RawDrive, read_timestamps

__all__ = ["CAM_TO_CAM_KEYS", "DRIVE_NAME", "EARTH_RADIUS", "IMU_TO_VELO_KEYS", "OBJECT_CALIB_KEYS", "OBJECT_TYPES",
           "OXTS_FIELDS", "VELO_TO_CAM_KEYS", "KittiFormatError", "ObjectDataset", "ObjectLabel", "RawDrive",
           "mercator", "oxts_pose", "oxts_rotation", "read_calib_file", "read_image", "read_label_image",
           "read_object_calibration", "read_object_labels", "read_oxts", "read_point_labels", "read_raw_calibration",
           "read_timestamps", "read_velodyne", "rect_to_velo", "velo_to_rect"]
