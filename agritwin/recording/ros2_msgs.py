"""ROS 2 message definitions (the .msg texts of ROS 2 Humble) as MCAP's ros2msg schema encoding wants them: the
type's own definition, then each type it uses after a line of 80 '=' and `MSG: pkg/Type`.

Kept as text so a recording needs no ROS installation; Foxglove and `ros2 bag` read the schemas from the file.
"""

from __future__ import annotations

SEPARATOR = "=" * 80

# Each type's own .msg text and the types it names (the closure is computed, so a definition lists direct uses only).
_MSGS: dict[str, tuple[str, tuple[str, ...]]] = {
    "builtin_interfaces/Time": ("int32 sec\nuint32 nanosec\n", ()),
    "builtin_interfaces/Duration": ("int32 sec\nuint32 nanosec\n", ()),
    "std_msgs/Header": ("builtin_interfaces/Time stamp\nstring frame_id\n", ("builtin_interfaces/Time",)),
    "std_msgs/String": ("string data\n", ()),
    "std_msgs/ColorRGBA": ("float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n", ()),
    "geometry_msgs/Vector3": ("float64 x\nfloat64 y\nfloat64 z\n", ()),
    "geometry_msgs/Point": ("float64 x\nfloat64 y\nfloat64 z\n", ()),
    "geometry_msgs/Quaternion": ("float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n", ()),
    "geometry_msgs/Pose": ("geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
                           ("geometry_msgs/Point", "geometry_msgs/Quaternion")),
    "geometry_msgs/PoseStamped": ("std_msgs/Header header\ngeometry_msgs/Pose pose\n",
                                  ("std_msgs/Header", "geometry_msgs/Pose")),
    "geometry_msgs/PoseWithCovariance": ("geometry_msgs/Pose pose\nfloat64[36] covariance\n", ("geometry_msgs/Pose",)),
    "geometry_msgs/Twist": ("geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
                            ("geometry_msgs/Vector3",)),
    "geometry_msgs/TwistWithCovariance": ("geometry_msgs/Twist twist\nfloat64[36] covariance\n",
                                          ("geometry_msgs/Twist",)),
    "geometry_msgs/Transform": ("geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
                                ("geometry_msgs/Vector3", "geometry_msgs/Quaternion")),
    "geometry_msgs/TransformStamped": ("std_msgs/Header header\nstring child_frame_id\n"
                                       "geometry_msgs/Transform transform\n",
                                       ("std_msgs/Header", "geometry_msgs/Transform")),
    "tf2_msgs/TFMessage": ("geometry_msgs/TransformStamped[] transforms\n", ("geometry_msgs/TransformStamped",)),
    "nav_msgs/Odometry": ("std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
                          "geometry_msgs/TwistWithCovariance twist\n",
                          ("std_msgs/Header", "geometry_msgs/PoseWithCovariance", "geometry_msgs/TwistWithCovariance")),
    "sensor_msgs/CompressedImage": ("std_msgs/Header header\nstring format\nuint8[] data\n", ("std_msgs/Header",)),
    "sensor_msgs/Imu": ("std_msgs/Header header\ngeometry_msgs/Quaternion orientation\n"
                        "float64[9] orientation_covariance\ngeometry_msgs/Vector3 angular_velocity\n"
                        "float64[9] angular_velocity_covariance\ngeometry_msgs/Vector3 linear_acceleration\n"
                        "float64[9] linear_acceleration_covariance\n",
                        ("std_msgs/Header", "geometry_msgs/Quaternion", "geometry_msgs/Vector3")),
    "sensor_msgs/NavSatStatus": ("int8 STATUS_NO_FIX=-1\nint8 STATUS_FIX=0\nint8 STATUS_SBAS_FIX=1\n"
                                 "int8 STATUS_GBAS_FIX=2\nuint16 SERVICE_GPS=1\nint8 status\nuint16 service\n", ()),
    "sensor_msgs/NavSatFix": ("uint8 COVARIANCE_TYPE_UNKNOWN=0\nuint8 COVARIANCE_TYPE_APPROXIMATED=1\n"
                              "std_msgs/Header header\nsensor_msgs/NavSatStatus status\nfloat64 latitude\n"
                              "float64 longitude\nfloat64 altitude\nfloat64[9] position_covariance\n"
                              "uint8 position_covariance_type\n", ("std_msgs/Header", "sensor_msgs/NavSatStatus")),
    "visualization_msgs/UVCoordinate": ("float32 u\nfloat32 v\n", ()),
    "visualization_msgs/MeshFile": ("string filename\nuint8[] data\n", ()),
    "visualization_msgs/Marker": (
        "int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n"
        "int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\nint32 MESH_RESOURCE=10\n"
        "int32 TRIANGLE_LIST=11\nint32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n"
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\ngeometry_msgs/Pose pose\n"
        "geometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\nbuiltin_interfaces/Duration lifetime\n"
        "bool frame_locked\ngeometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\nstring texture_resource\n"
        "sensor_msgs/CompressedImage texture\nvisualization_msgs/UVCoordinate[] uv_coordinates\nstring text\n"
        "string mesh_resource\nvisualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials\n",
        ("std_msgs/Header", "geometry_msgs/Pose", "geometry_msgs/Vector3", "std_msgs/ColorRGBA",
         "builtin_interfaces/Duration", "geometry_msgs/Point", "sensor_msgs/CompressedImage",
         "visualization_msgs/UVCoordinate", "visualization_msgs/MeshFile")),
    "visualization_msgs/MarkerArray": ("visualization_msgs/Marker[] markers\n", ("visualization_msgs/Marker",)),
    # Ours: one fleet-protocol message (docs/fleet.md) as a robot sent or received it. The type and seq are copied
    # out of the JSON so Foxglove can filter and plot on them (`/r1/fleet/sent{type=="telemetry"}.seq`).
    "agritwin_msgs/FleetMessage": (
        "# stamp: simulated time the robot sent or received it; frame_id: the robot's id\n"
        "std_msgs/Header header\n"
        "# hello, telemetry, mission, reassign or ack\n"
        "string type\n"
        "int64 seq\n"
        "# the message exactly as it was on the wire (JSON, protocol version in \"v\")\n"
        "string json\n", ("std_msgs/Header",)),
}


def definition(datatype: str) -> str:
    """The full ros2msg schema text of `datatype`: its own definition, then every type it depends on once."""
    order: list[str] = []

    def visit(name: str) -> None:
        for dep in _MSGS[name][1]:
            if dep not in order:
                order.append(dep)
                visit(dep)

    visit(datatype)
    parts = [_MSGS[datatype][0]]
    for dep in order:
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{_MSGS[dep][0]}")
    return "\n".join(parts)


def datatypes() -> tuple[str, ...]:
    return tuple(_MSGS)
