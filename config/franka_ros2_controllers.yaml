# Add to the controllers.yaml passed to franka_ros2's franka.launch.py (controllers_yaml:=...):
# a ros2_control effort forwarder on the seven FR3 joints at 1 kHz. sit_controller publishes
# std_msgs/Float64MultiArray efforts (Nm, beyond gravity) on /effort_controller/commands.
# With an arm prefix (e.g. left_), prefix the joint names here as well.
controller_manager:
  ros__parameters:
    update_rate: 1000  # Hz
    effort_controller:
      type: effort_controllers/JointGroupEffortController

effort_controller:
  ros__parameters:
    joints:
      - fr3_joint1
      - fr3_joint2
      - fr3_joint3
      - fr3_joint4
      - fr3_joint5
      - fr3_joint6
      - fr3_joint7
