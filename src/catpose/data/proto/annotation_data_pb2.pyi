from collections.abc import Iterable as _Iterable
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar

from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from google.protobuf.internal import containers as _containers

from . import a_r_capture_metadata_pb2 as _a_r_capture_metadata_pb2
from . import object_pb2 as _object_pb2

DESCRIPTOR: _descriptor.FileDescriptor

class NormalizedPoint2D(_message.Message):
    __slots__ = ("x", "y", "depth")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    DEPTH_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    depth: float
    def __init__(self, x: float | None = ..., y: float | None = ..., depth: float | None = ...) -> None: ...

class Point3D(_message.Message):
    __slots__ = ("x", "y", "z")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    def __init__(self, x: float | None = ..., y: float | None = ..., z: float | None = ...) -> None: ...

class AnnotatedKeyPoint(_message.Message):
    __slots__ = ("id", "point_3d", "point_2d")
    ID_FIELD_NUMBER: _ClassVar[int]
    POINT_3D_FIELD_NUMBER: _ClassVar[int]
    POINT_2D_FIELD_NUMBER: _ClassVar[int]
    id: int
    point_3d: Point3D
    point_2d: NormalizedPoint2D
    def __init__(self, id: int | None = ..., point_3d: Point3D | _Mapping | None = ..., point_2d: NormalizedPoint2D | _Mapping | None = ...) -> None: ...

class ObjectAnnotation(_message.Message):
    __slots__ = ("object_id", "keypoints", "visibility")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    KEYPOINTS_FIELD_NUMBER: _ClassVar[int]
    VISIBILITY_FIELD_NUMBER: _ClassVar[int]
    object_id: int
    keypoints: _containers.RepeatedCompositeFieldContainer[AnnotatedKeyPoint]
    visibility: float
    def __init__(self, object_id: int | None = ..., keypoints: _Iterable[AnnotatedKeyPoint | _Mapping] | None = ..., visibility: float | None = ...) -> None: ...

class FrameAnnotation(_message.Message):
    __slots__ = ("frame_id", "annotations", "camera", "timestamp", "plane_center", "plane_normal")
    FRAME_ID_FIELD_NUMBER: _ClassVar[int]
    ANNOTATIONS_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    PLANE_CENTER_FIELD_NUMBER: _ClassVar[int]
    PLANE_NORMAL_FIELD_NUMBER: _ClassVar[int]
    frame_id: int
    annotations: _containers.RepeatedCompositeFieldContainer[ObjectAnnotation]
    camera: _a_r_capture_metadata_pb2.ARCamera
    timestamp: float
    plane_center: _containers.RepeatedScalarFieldContainer[float]
    plane_normal: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, frame_id: int | None = ..., annotations: _Iterable[ObjectAnnotation | _Mapping] | None = ..., camera: _a_r_capture_metadata_pb2.ARCamera | _Mapping | None = ..., timestamp: float | None = ..., plane_center: _Iterable[float] | None = ..., plane_normal: _Iterable[float] | None = ...) -> None: ...

class Sequence(_message.Message):
    __slots__ = ("objects", "frame_annotations")
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    FRAME_ANNOTATIONS_FIELD_NUMBER: _ClassVar[int]
    objects: _containers.RepeatedCompositeFieldContainer[_object_pb2.Object]
    frame_annotations: _containers.RepeatedCompositeFieldContainer[FrameAnnotation]
    def __init__(self, objects: _Iterable[_object_pb2.Object | _Mapping] | None = ..., frame_annotations: _Iterable[FrameAnnotation | _Mapping] | None = ...) -> None: ...
