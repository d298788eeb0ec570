"""The QoS profiles of every live topic, built here only (a bag's recorded profiles are
sit_controller.bag.qos's):

    ROBOT_QOS       reliable, keep last 10: rclcpp's SystemDefaults as franka_ros2 uses them (the
                    forwarder's command subscription, the joint_state_broadcaster); the command topic's
                    every publisher and subscriber (controller, guard, bridge) and the bridge's state
    STATE_QOS       reliable, keep last 1: the controller's state subscription (no stale queue)
    TELEMETRY_QOS   reliable, keep last 100: the controller's ~/telemetry
    PARAMETERS_QOS  reliable, keep last 1, transient local: ~/parameters (a late subscriber gets the last)
    ROBOT_STATE_QOS rclpy's system default: franka_robot_state_broadcaster's publisher
    CAPPED_QOS      best effort, keep last 1: the Foxglove relay's reader of a rate-capped topic
    RECORDING_QOS   reliable, keep all: sit-experiment --transport ros's reader of every telemetry row
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_system_default

ROBOT_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
COMMAND_QOS = ROBOT_QOS
STATE_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
TELEMETRY_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
PARAMETERS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
ROBOT_STATE_QOS = qos_profile_system_default
CAPPED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
RECORDING_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
CONTROLLER_QOS = {'state': STATE_QOS, 'command': COMMAND_QOS, 'telemetry': TELEMETRY_QOS,
                  'parameters': PARAMETERS_QOS}
"""The controller node's profile of each of its topics (its transport and its bag take them by role)."""
