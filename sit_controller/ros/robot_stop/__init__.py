"""The robot's stop and start through the controller manager (`switch_controller`): forwarder_switch
(the one client, non-blocking), controller_stop (the controller node's stop at a fault and at shutdown,
its start at ~/rearm), guard (the command guard's rules, pure: when the commands have stopped, and what
the guard then does)."""
