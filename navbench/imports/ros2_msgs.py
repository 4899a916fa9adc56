"""The ROS 2 message definitions navbench's bags use (ros2msg schemas, each followed by its
dependencies as rosbag2 writes them: sections separated by `====` lines and headed `MSG: type`),
from the public ROS 2 interface packages (std_msgs, builtin_interfaces, geometry_msgs, sensor_msgs,
nav_msgs); fields and constants only, the comments left out."""

from __future__ import annotations

_SEP = "=" * 80 + "\n"

_DEFS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/PoseWithCovariance": "Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/Twist": "Vector3 linear\nVector3 angular\n",
    "geometry_msgs/TwistWithCovariance": "Twist twist\nfloat64[36] covariance\n",
    "sensor_msgs/NavSatStatus": (
        "int8 STATUS_NO_FIX = -1\nint8 STATUS_FIX = 0\nint8 STATUS_SBAS_FIX = 1\nint8 STATUS_GBAS_FIX = 2\n"
        "int8 status\n"
        "uint16 SERVICE_GPS = 1\nuint16 SERVICE_GLONASS = 2\nuint16 SERVICE_COMPASS = 4\nuint16 SERVICE_GALILEO = 8\n"
        "uint16 service\n"
    ),
}

_MAIN = {
    "sensor_msgs/msg/Imu": (
        "std_msgs/Header header\ngeometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n"
        "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n"
        "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
        ("std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Quaternion", "geometry_msgs/Vector3"),
    ),
    "sensor_msgs/msg/NavSatFix": (
        "std_msgs/Header header\nNavSatStatus status\nfloat64 latitude\nfloat64 longitude\nfloat64 altitude\n"
        "float64[9] position_covariance\n"
        "uint8 COVARIANCE_TYPE_UNKNOWN = 0\nuint8 COVARIANCE_TYPE_APPROXIMATED = 1\n"
        "uint8 COVARIANCE_TYPE_DIAGONAL_KNOWN = 2\nuint8 COVARIANCE_TYPE_KNOWN = 3\n"
        "uint8 position_covariance_type\n",
        ("std_msgs/Header", "builtin_interfaces/Time", "sensor_msgs/NavSatStatus"),
    ),
    "geometry_msgs/msg/TwistWithCovarianceStamped": (
        "std_msgs/Header header\nTwistWithCovariance twist\n",
        (
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ),
    ),
    "nav_msgs/msg/Odometry": (
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
        "geometry_msgs/TwistWithCovariance twist\n",
        (
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ),
    ),
}

# the schema text of each message type, by its ROS 2 name
SCHEMAS = {
    name: text + "".join(f"{_SEP}MSG: {dep}\n{_DEFS[dep]}" for dep in deps) for name, (text, deps) in _MAIN.items()
}
IMU, NAVSATFIX, TWIST, ODOMETRY = SCHEMAS  # the four type names


def same_type(schema_name: str, type_name: str) -> bool:
    """Whether a bag's schema name is the type (sensor_msgs/msg/Imu or the short sensor_msgs/Imu)."""
    return schema_name in (type_name, type_name.replace("/msg/", "/"))
