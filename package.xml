<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sit_controller</name>
  <version>0.1.0</version>
  <description>
    Adaptive barrier torque controller with prescribed settling time, joint position/velocity
    limits and torque limits (SIT constraints) for the Franka Research 3, with a MuJoCo bridge
    that emulates the franka_ros2 effort interface.
  </description>
  <maintainer email="dev@sit-controller.invalid">sit_controller developers</maintainer>
  <license>Apache-2.0</license>

  <!-- launch/*.launch.py (ros2 launch sit_controller sim.launch.py); robot.launch.py also needs franka_bringup and controller_manager, which come with franka_ros2 -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- the robot's own interfaces (franka_ros2 jazzy): the bridge serves ErrorRecovery and publishes
       FrankaRobotState; on a ROS install they come from franka_ros2, here interfaces/build.sh builds them -->
  <exec_depend>franka_msgs</exec_depend>
  <exec_depend>controller_manager_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <!-- rosdep keys of requirements.txt's Python dependencies (rosdistro rosdep/python.yaml; *-pip keys
       install from PyPI; mcap-ros2-support brings mcap). test_ros_package.py keeps the two in step. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- sit-sweep (offline gain maps on Dask) needs dask, distributed and pyarrow from pip:
       pip install -r requirements.txt; the nodes do not. sit-foxglove (foxglove_relay) needs
       foxglove-sdk from pip likewise (no rosdep key); the controller and the bridge do not. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
