from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ARCamera(_message.Message):
    __slots__ = ("tracking_state", "tracking_state_reason", "transform", "euler_angles", "image_resolution_width", "image_resolution_height", "intrinsics", "projection_matrix", "view_matrix")
    class TrackingState(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
        __slots__ = ()
        UNDEFINED_TRACKING_STATE: _ClassVar[ARCamera.TrackingState]
        UNAVAILABLE: _ClassVar[ARCamera.TrackingState]
        LIMITED: _ClassVar[ARCamera.TrackingState]
        NORMAL: _ClassVar[ARCamera.TrackingState]
    UNDEFINED_TRACKING_STATE: ARCamera.TrackingState
    UNAVAILABLE: ARCamera.TrackingState
    LIMITED: ARCamera.TrackingState
    NORMAL: ARCamera.TrackingState
    class TrackingStateReason(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
        __slots__ = ()
        UNDEFINED_TRACKING_STATE_REASON: _ClassVar[ARCamera.TrackingStateReason]
        NONE: _ClassVar[ARCamera.TrackingStateReason]
        INITIALIZING: _ClassVar[ARCamera.TrackingStateReason]
        EXCESSIVE_MOTION: _ClassVar[ARCamera.TrackingStateReason]
        INSUFFICIENT_FEATURES: _ClassVar[ARCamera.TrackingStateReason]
        RELOCALIZING: _ClassVar[ARCamera.TrackingStateReason]
    UNDEFINED_TRACKING_STATE_REASON: ARCamera.TrackingStateReason
    NONE: ARCamera.TrackingStateReason
    INITIALIZING: ARCamera.TrackingStateReason
    EXCESSIVE_MOTION: ARCamera.TrackingStateReason
    INSUFFICIENT_FEATURES: ARCamera.TrackingStateReason
    RELOCALIZING: ARCamera.TrackingStateReason
    class EulerAngles(_message.Message):
        __slots__ = ("roll", "pitch", "yaw")
        ROLL_FIELD_NUMBER: _ClassVar[int]
        PITCH_FIELD_NUMBER: _ClassVar[int]
        YAW_FIELD_NUMBER: _ClassVar[int]
        roll: float
        pitch: float
        yaw: float
        def __init__(self, roll: _Optional[float] = ..., pitch: _Optional[float] = ..., yaw: _Optional[float] = ...) -> None: ...
    TRACKING_STATE_FIELD_NUMBER: _ClassVar[int]
    TRACKING_STATE_REASON_FIELD_NUMBER: _ClassVar[int]
    TRANSFORM_FIELD_NUMBER: _ClassVar[int]
    EULER_ANGLES_FIELD_NUMBER: _ClassVar[int]
    IMAGE_RESOLUTION_WIDTH_FIELD_NUMBER: _ClassVar[int]
    IMAGE_RESOLUTION_HEIGHT_FIELD_NUMBER: _ClassVar[int]
    INTRINSICS_FIELD_NUMBER: _ClassVar[int]
    PROJECTION_MATRIX_FIELD_NUMBER: _ClassVar[int]
    VIEW_MATRIX_FIELD_NUMBER: _ClassVar[int]
    tracking_state: ARCamera.TrackingState
    tracking_state_reason: ARCamera.TrackingStateReason
    transform: _containers.RepeatedScalarFieldContainer[float]
    euler_angles: ARCamera.EulerAngles
    image_resolution_width: int
    image_resolution_height: int
    intrinsics: _containers.RepeatedScalarFieldContainer[float]
    projection_matrix: _containers.RepeatedScalarFieldContainer[float]
    view_matrix: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, tracking_state: _Optional[_Union[ARCamera.TrackingState, str]] = ..., tracking_state_reason: _Optional[_Union[ARCamera.TrackingStateReason, str]] = ..., transform: _Optional[_Iterable[float]] = ..., euler_angles: _Optional[_Union[ARCamera.EulerAngles, _Mapping]] = ..., image_resolution_width: _Optional[int] = ..., image_resolution_height: _Optional[int] = ..., intrinsics: _Optional[_Iterable[float]] = ..., projection_matrix: _Optional[_Iterable[float]] = ..., view_matrix: _Optional[_Iterable[float]] = ...) -> None: ...

class ARPlaneAnchor(_message.Message):
    __slots__ = ("identifier", "transform", "alignment", "center", "extent")
    class Alignment(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
        __slots__ = ()
        UNDEFINED: _ClassVar[ARPlaneAnchor.Alignment]
        HORIZONTAL: _ClassVar[ARPlaneAnchor.Alignment]
        VERTICAL: _ClassVar[ARPlaneAnchor.Alignment]
    UNDEFINED: ARPlaneAnchor.Alignment
    HORIZONTAL: ARPlaneAnchor.Alignment
    VERTICAL: ARPlaneAnchor.Alignment
    class PlaneVector(_message.Message):
        __slots__ = ("x", "y", "z")
        X_FIELD_NUMBER: _ClassVar[int]
        Y_FIELD_NUMBER: _ClassVar[int]
        Z_FIELD_NUMBER: _ClassVar[int]
        x: float
        y: float
        z: float
        def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...
    IDENTIFIER_FIELD_NUMBER: _ClassVar[int]
    TRANSFORM_FIELD_NUMBER: _ClassVar[int]
    ALIGNMENT_FIELD_NUMBER: _ClassVar[int]
    CENTER_FIELD_NUMBER: _ClassVar[int]
    EXTENT_FIELD_NUMBER: _ClassVar[int]
    identifier: str
    transform: _containers.RepeatedScalarFieldContainer[float]
    alignment: ARPlaneAnchor.Alignment
    center: ARPlaneAnchor.PlaneVector
    extent: ARPlaneAnchor.PlaneVector
    def __init__(self, identifier: _Optional[str] = ..., transform: _Optional[_Iterable[float]] = ..., alignment: _Optional[_Union[ARPlaneAnchor.Alignment, str]] = ..., center: _Optional[_Union[ARPlaneAnchor.PlaneVector, _Mapping]] = ..., extent: _Optional[_Union[ARPlaneAnchor.PlaneVector, _Mapping]] = ...) -> None: ...

class ARPointCloud(_message.Message):
    __slots__ = ("count", "point", "identifier")
    class Point(_message.Message):
        __slots__ = ("x", "y", "z")
        X_FIELD_NUMBER: _ClassVar[int]
        Y_FIELD_NUMBER: _ClassVar[int]
        Z_FIELD_NUMBER: _ClassVar[int]
        x: float
        y: float
        z: float
        def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...
    COUNT_FIELD_NUMBER: _ClassVar[int]
    POINT_FIELD_NUMBER: _ClassVar[int]
    IDENTIFIER_FIELD_NUMBER: _ClassVar[int]
    count: int
    point: _containers.RepeatedCompositeFieldContainer[ARPointCloud.Point]
    identifier: _containers.RepeatedScalarFieldContainer[int]
    def __init__(self, count: _Optional[int] = ..., point: _Optional[_Iterable[_Union[ARPointCloud.Point, _Mapping]]] = ..., identifier: _Optional[_Iterable[int]] = ...) -> None: ...

class ARFrame(_message.Message):
    __slots__ = ("timestamp", "camera", "plane_anchor", "raw_feature_points")
    TIMESTAMP_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    PLANE_ANCHOR_FIELD_NUMBER: _ClassVar[int]
    RAW_FEATURE_POINTS_FIELD_NUMBER: _ClassVar[int]
    timestamp: float
    camera: ARCamera
    plane_anchor: _containers.RepeatedCompositeFieldContainer[ARPlaneAnchor]
    raw_feature_points: ARPointCloud
    def __init__(self, timestamp: _Optional[float] = ..., camera: _Optional[_Union[ARCamera, _Mapping]] = ..., plane_anchor: _Optional[_Iterable[_Union[ARPlaneAnchor, _Mapping]]] = ..., raw_feature_points: _Optional[_Union[ARPointCloud, _Mapping]] = ...) -> None: ...
