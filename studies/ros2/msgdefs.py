"""The ROS 2 message definitions the recording uses, as MCAP schemas (encoding ros2msg).

A schema is the type's .msg text followed by those of the types it uses, each once, depth first in the order
of their fields (each after a line of 80 `=` and `MSG: package/Type`): the form ROS 2's rosbag2 and Foxglove
read. The definitions are those of the ROS 2 standard interfaces (common_interfaces, Humble), whose decoding
the tests check with an independent reader.
"""
import re

#: Each message's own .msg text (constants and fields), by its package/Type name.
DEFINITIONS = {
    'builtin_interfaces/Time': 'int32 sec\nuint32 nanosec\n',
    'builtin_interfaces/Duration': 'int32 sec\nuint32 nanosec\n',
    'std_msgs/Header': 'builtin_interfaces/Time stamp\nstring frame_id\n',
    'std_msgs/ColorRGBA': 'float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n',
    'std_msgs/MultiArrayDimension': 'string label\nuint32 size\nuint32 stride\n',
    'std_msgs/MultiArrayLayout': 'std_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n',
    'std_msgs/Float64MultiArray': 'std_msgs/MultiArrayLayout layout\nfloat64[] data\n',
    'geometry_msgs/Point': 'float64 x\nfloat64 y\nfloat64 z\n',
    'geometry_msgs/Vector3': 'float64 x\nfloat64 y\nfloat64 z\n',
    'geometry_msgs/Quaternion': 'float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n',
    'geometry_msgs/Pose': 'geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n',
    'geometry_msgs/PoseStamped': 'std_msgs/Header header\ngeometry_msgs/Pose pose\n',
    'geometry_msgs/PoseWithCovariance': 'geometry_msgs/Pose pose\nfloat64[36] covariance\n',
    'geometry_msgs/Twist': 'geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n',
    'geometry_msgs/TwistWithCovariance': 'geometry_msgs/Twist twist\nfloat64[36] covariance\n',
    'geometry_msgs/TwistWithCovarianceStamped': 'std_msgs/Header header\ngeometry_msgs/TwistWithCovariance twist\n',
    'geometry_msgs/Transform': 'geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n',
    'geometry_msgs/TransformStamped': (
        'std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n'),
    'geometry_msgs/Vector3Stamped': 'std_msgs/Header header\ngeometry_msgs/Vector3 vector\n',
    'nav_msgs/Odometry': (
        'std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n'
        'geometry_msgs/TwistWithCovariance twist\n'),
    'nav_msgs/Path': 'std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n',
    'tf2_msgs/TFMessage': 'geometry_msgs/TransformStamped[] transforms\n',
    'sensor_msgs/CompressedImage': 'std_msgs/Header header\nstring format\nuint8[] data\n',
    'sensor_msgs/FluidPressure': 'std_msgs/Header header\nfloat64 fluid_pressure\nfloat64 variance\n',
    'sensor_msgs/Imu': (
        'std_msgs/Header header\n'
        'geometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n'
        'geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n'
        'geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n'),
    'visualization_msgs/UVCoordinate': 'float32 u\nfloat32 v\n',
    'visualization_msgs/MeshFile': 'string filename\nuint8[] data\n',
    'visualization_msgs/Marker': (
        'int32 ARROW=0\nint32 CUBE=1\nint32 SPHERE=2\nint32 CYLINDER=3\nint32 LINE_STRIP=4\nint32 LINE_LIST=5\n'
        'int32 CUBE_LIST=6\nint32 SPHERE_LIST=7\nint32 POINTS=8\nint32 TEXT_VIEW_FACING=9\n'
        'int32 MESH_RESOURCE=10\nint32 TRIANGLE_LIST=11\n'
        'int32 ADD=0\nint32 MODIFY=0\nint32 DELETE=2\nint32 DELETEALL=3\n'
        'std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n'
        'geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n'
        'builtin_interfaces/Duration lifetime\nbool frame_locked\n'
        'geometry_msgs/Point[] points\nstd_msgs/ColorRGBA[] colors\n'
        'string texture_resource\nsensor_msgs/CompressedImage texture\n'
        'visualization_msgs/UVCoordinate[] uv_coordinates\n'
        'string text\nstring mesh_resource\nvisualization_msgs/MeshFile mesh_file\n'
        'bool mesh_use_embedded_materials\n'),
    'visualization_msgs/MarkerArray': 'visualization_msgs/Marker[] markers\n',
}

SEPARATOR = '=' * 80 + '\n'


def _used_types(name: str) -> list[str]:
    """The package/Type names of `name`'s fields, in their order (arrays by their element type)."""
    fields = (line.split()[0] for line in DEFINITIONS[name].splitlines())
    return [re.sub(r'\[\d*\]$', '', kind) for kind in fields if '/' in kind]


def schema(type_name: str) -> str:
    """The ros2msg schema text of a ROS 2 type named 'package/msg/Type': its definition and those it uses."""
    root = type_name.replace('/msg/', '/')
    order = []

    def visit(name: str) -> None:
        for used in _used_types(name):
            if used not in order:
                order.append(used)
                visit(used)
    visit(root)
    return DEFINITIONS[root] + ''.join(f'{SEPARATOR}MSG: {name}\n{DEFINITIONS[name]}' for name in order)


#: The schema text of each type the recording writes, by its ROS 2 name.
MSGDEFS = {name: schema(name) for name in (
    'nav_msgs/msg/Odometry', 'geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Path', 'tf2_msgs/msg/TFMessage',
    'std_msgs/msg/Float64MultiArray', 'geometry_msgs/msg/Vector3Stamped', 'visualization_msgs/msg/MarkerArray',
    'sensor_msgs/msg/Imu', 'sensor_msgs/msg/FluidPressure', 'geometry_msgs/msg/TwistWithCovarianceStamped')}
