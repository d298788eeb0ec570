"""Fr3Plant behaves like the real FR3 under torque control: gravity compensation, torque clip and
rate limit, bad commands, determinism, payload, wrench pulses and a load on a cable."""

import numpy as np
import pytest

from sim_bridge.model import build_model
from sim_bridge.plant import Fr3Plant, WrenchPulse
from sit_controller.models import HOME_Q, TAU_MAX_NM

ZERO_NM = np.zeros(7)
GRAVITY_M_S2 = 9.81


def run(plant, seconds, command_nm=ZERO_NM):
    for _ in range(round(seconds / plant.dt_s)):
        plant.step(command_nm)
    return plant.observe()


def drift_rad(plant):
    return np.abs(plant.observe()[1] - HOME_Q).max()


def test_gravity_compensation_holds_the_arm_at_zero_command():
    held = Fr3Plant()
    t_s, _, _, tau_nm = run(held, 1.0)
    assert t_s == 1.0
    assert drift_rad(held) < 1e-3
    # the joint torque sensors see the gravity-compensation torque
    assert np.abs(tau_nm).max() > 10.0


def test_without_gravity_compensation_the_arm_falls():
    falling = Fr3Plant(gravity_compensation=False)
    _, _, _, tau_nm = run(falling, 1.0)
    assert drift_rad(falling) > 0.05
    np.testing.assert_array_equal(tau_nm, ZERO_NM)


def _stepped_87_nm(ticks: int = 100) -> Fr3Plant:
    plant = Fr3Plant(command_delay_ticks=0)
    for _ in range(ticks):
        plant.step(np.full(7, 87.0))
    return plant


def test_a_step_command_rises_one_newton_metre_per_tick_up_to_tau_max():
    plant = Fr3Plant(command_delay_ticks=0)
    for tick in range(1, 101):
        plant.step(np.full(7, 87.0))
        np.testing.assert_array_equal(plant.last_applied_torque_nm,
                                      np.minimum(float(tick), TAU_MAX_NM))
        assert np.all(np.abs(plant.data.ctrl) <= TAU_MAX_NM)


def test_clipped_ticks_are_counted():
    assert _stepped_87_nm().clipped_ticks == 100  # joints 5-7: 87 > 12 Nm on every tick


def test_rate_limited_ticks_are_counted():
    assert _stepped_87_nm().rate_limited_ticks == 86  # ticks 1..86, until joints 1-4 reach 87 Nm


def test_reset_zeroes_the_counters():
    plant = _stepped_87_nm()
    plant.reset(HOME_Q)
    assert plant.clipped_ticks == plant.rate_limited_ticks == 0


def test_reset_zeroes_the_last_command():
    plant = _stepped_87_nm()
    plant.reset(HOME_Q)
    plant.step(np.full(7, -87.0))  # rate-limited from zero again, not from the 87 Nm before the reset
    np.testing.assert_array_equal(plant.last_applied_torque_nm, -np.ones(7))


def test_libfranka_low_pass_without_rate_limit_follows_the_first_order_filter():
    plant = Fr3Plant(command_cutoff_hz=100.0, dtau_max_nm_s=np.inf, command_delay_ticks=0)
    gain = plant.dt_s / (plant.dt_s + 1.0 / (2 * np.pi * 100.0))
    step_nm = np.full(7, 5.0)
    for tick in range(1, 20):
        plant.step(step_nm)
        np.testing.assert_allclose(plant.last_applied_torque_nm, 5.0 * (1.0 - (1.0 - gain) ** tick), rtol=1e-12)
    assert plant.rate_limited_ticks == 0


def test_friction_residual_fraction_scales_only_the_arm_joint_friction():
    model = build_model()
    plant = Fr3Plant(model=model, friction_residual_fraction=0.25)
    arm = slice(0, 7)
    np.testing.assert_allclose(plant.model.dof_frictionloss[arm], 0.25 * model.dof_frictionloss[arm])
    assert model.dof_frictionloss[arm].min() > 0.0                         # the caller's model is untouched
    # with the friction fully compensated a small held torque moves the arm; the model's friction hides it
    small_nm = np.array([0.5, 0, 0, 0, 0, 0, 0])
    moved = [drift_rad_of(Fr3Plant(friction_residual_fraction=f), small_nm) for f in (0.0, 1.0)]
    assert moved[0] > 0.05 and moved[1] < 0.1 * moved[0]


def drift_rad_of(plant, command_nm, seconds=1.0):
    run(plant, seconds, command_nm)
    return drift_rad(plant)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_command_raises_leaving_the_plant_unchanged(bad):
    plant = Fr3Plant(command_delay_ticks=0)
    plant.step(np.full(7, 0.5))
    command_nm = np.full(7, 0.5)
    command_nm[3] = bad
    with pytest.raises(ValueError):
        plant.step(command_nm)
    with pytest.raises(ValueError):
        plant.step(np.zeros(6))
    assert plant.time_s == 0.001
    np.testing.assert_array_equal(plant.last_applied_torque_nm, np.full(7, 0.5))


@pytest.mark.parametrize("delay_ticks", [0, 1, 2, 3])
def test_command_k_acts_on_tick_k_plus_the_delay_after_zeros(delay_ticks):
    plant = Fr3Plant(command_delay_ticks=delay_ticks)
    commands_nm = [np.full(7, 0.1 * (k + 1)) for k in range(8)]   # each step inside the 1 Nm/tick rate
    for _ in range(2):                                                         # reset empties the delay line
        for k, command_nm in enumerate(commands_nm):
            plant.step(command_nm)
            expected_nm = commands_nm[k - delay_ticks] if k >= delay_ticks else ZERO_NM
            np.testing.assert_array_equal(plant.last_applied_torque_nm, expected_nm)
        plant.reset(HOME_Q)


@pytest.mark.parametrize("delay_ticks", [-1, 4, 1.5])
def test_command_delay_outside_0_to_3_ticks_is_refused(delay_ticks):
    with pytest.raises(ValueError, match='command_delay_ticks'):
        Fr3Plant(command_delay_ticks=delay_ticks)


def test_deterministic_for_a_seed():
    def trajectory(seed):
        plant = Fr3Plant(seed=seed, q_noise_std_rad=1e-4, dq_noise_std_rad_s=1e-3)
        rows = []
        for tick in range(300):
            plant.step(np.sin(0.02 * tick) * np.array([5.0, 5.0, 3.0, 3.0, 1.0, 1.0, 1.0]))
            _, q, dq, tau = plant.observe()
            rows.append(np.concatenate([q, dq, tau, plant.data.qpos]))
        return np.array(rows)

    first, again, other = trajectory(3), trajectory(3), trajectory(4)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first[:, :7], other[:, :7])  # the measurement noise differs
    np.testing.assert_array_equal(first[:, 21:], other[:, 21:])  # the true state does not


def test_observe_returns_preallocated_arrays():
    plant = Fr3Plant()
    first = plant.observe()
    plant.step(ZERO_NM)
    assert all(a is b for a, b in zip(first[1:], plant.observe()[1:], strict=True))


def test_payload_makes_the_arm_sag_only_after_it_is_attached():
    plant = Fr3Plant(payload_mass_kg=2.0, payload_attach_time_s=0.5)
    z0_m = plant.flange_position_m()[2]
    run(plant, 0.5)
    assert drift_rad(plant) < 1e-6
    assert plant.model.body("payload").mass[0] == 2.0
    run(plant, 0.5)
    assert drift_rad(plant) > 0.01
    assert plant.flange_position_m()[2] < z0_m - 0.005
    plant.reset(HOME_Q)  # detaches again until the attach time
    assert plant.model.body("payload").mass[0] < 1e-5


def test_wrench_pulse_moves_the_arm_only_from_its_start():
    pulse = WrenchPulse(start_s=0.3, duration_s=0.1, force_n=(0, 0, -40.0), torque_nm=(0, 0, 2.0))
    plant = Fr3Plant(wrench_pulses=[pulse])
    rotation0 = plant.flange_rotation()
    run(plant, 0.3)
    assert drift_rad(plant) < 1e-6
    run(plant, 0.1)
    assert drift_rad(plant) > 1e-2
    assert not np.allclose(plant.flange_rotation(), rotation0)
    # the last pulse tick: the wrench sits on the payload body, whose centre of mass is the flange
    np.testing.assert_array_equal(plant.data.xfrc_applied[plant.model.body("payload").id],
                                  [0, 0, -40, 0, 0, 2])
    np.testing.assert_array_equal(plant.data.xipos[plant.model.body("payload").id],
                                  plant.flange_position_m())
    plant.step(ZERO_NM)
    assert np.all(plant.data.xfrc_applied == 0)


def test_suspended_load_rests_slack_then_is_lifted_taut():
    mass_kg, length_m = 1.0, 0.3
    model = build_model(suspended_load_mass_kg=mass_kg, cable_length_m=length_m)
    assert (model.nq, model.nv) == (14, 13)  # the free joint adds 7 qpos / 6 dofs
    plant = Fr3Plant(model=model)
    np.testing.assert_array_equal(plant.observe()[1], HOME_Q)
    gains_nm_rad, damping_nm_s_rad = 300.0, 30.0  # a PD law holds the arm, then lifts the flange
    lifted_q = HOME_Q + np.array([0.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0])   # flange 0.19 m higher
    tensions_n = []
    for k in range(3000):
        target = HOME_Q if k < 1000 else HOME_Q + min((k - 1000) / 1000, 1.0) * (lifted_q - HOME_Q)
        _, q, dq, _ = plant.observe()
        plant.step(gains_nm_rad * (target - q) - damping_nm_s_rad * dq)
        tensions_n.append(plant.cable_tension_n())
    load_z_m = plant.data.xpos[plant.model.body("load").id][2]
    # resting on its support 0.27 m below the flange: slack for the whole first second
    assert max(tensions_n[:1000]) == 0.0
    # lifted by more than the 3 cm of slack: the load hangs on the cable, off its support
    assert min(tensions_n[-300:]) > 0.0
    assert np.mean(tensions_n[-300:]) == pytest.approx(mass_kg * GRAVITY_M_S2, rel=0.05)
    assert plant.flange_position_m()[2] - load_z_m == pytest.approx(length_m, abs=2e-3)
    with pytest.raises(RuntimeError):
        Fr3Plant().cable_tension_n()


def test_the_robots_stop_holds_the_posture_against_an_unknown_payload():
    """Stopped (franka_hardware's stopRobot), the joint controllers hold the stop posture instead of
    applying the command: a 3 kg payload the gravity compensation does not know sags the arm by
    about its torque over the hold stiffness, not the fall of a floating arm; released, torque
    control starts from zero (rate-limited from 0)."""
    from sim_bridge.robot_hold import HOLD_STIFFNESS_NM_RAD
    floating, held = Fr3Plant(payload_mass_kg=3.0), Fr3Plant(payload_mass_kg=3.0)
    held.set_holding(True)
    assert held.holding
    run(floating, 2.0)
    run(held, 2.0, np.full(7, 50.0))                  # the command is not applied while stopped
    assert drift_rad(floating) > 0.3
    assert drift_rad(held) < 0.02
    sag = np.abs(held.observe()[1] - HOME_Q)
    applied = held.last_applied_torque_nm
    np.testing.assert_allclose(np.abs(applied), sag * HOLD_STIFFNESS_NM_RAD, rtol=0.05, atol=0.05)
    assert np.abs(held.observe()[2]).max() < 1e-3      # at rest, no oscillation left
    held.set_holding(False)
    for _ in range(held.command_delay_ticks):         # the stack's delay: nothing sent while stopped acts
        held.step(np.full(7, 50.0))
        np.testing.assert_allclose(held.last_applied_torque_nm, np.zeros(7))
    held.step(np.full(7, 50.0))
    np.testing.assert_allclose(held.last_applied_torque_nm, np.full(7, 1.0))   # from zero, 1 Nm per tick


def test_the_hold_brakes_a_fast_joint_to_a_stop_without_swinging_back():
    """Joint 7 at 5 rad/s when the robot stops (a velocity reflex): braked at its torque limit to rest,
    then held there; a hold around the stop posture would pull it back at ~3 rad/s."""
    from sim_bridge.robot_hold import HOLD_REST_RAD_S
    plant = Fr3Plant()
    plant.reset(HOME_Q, np.array([0.0] * 6 + [5.0]))
    plant.set_holding(True)
    q7, dq7 = [], []
    for _ in range(300):
        plant.step(ZERO_NM)
        q7.append(plant.position_rad[6])
        dq7.append(plant.velocity_rad_s[6])
    assert min(dq7) > -HOLD_REST_RAD_S                 # never back faster than the rest speed
    assert max(q7) - q7[-1] < 2e-3 and abs(dq7[-1]) < 1e-2
    assert 0.01 < q7[-1] - HOME_Q[6] < 0.2             # it went on while braking, then stopped


def test_the_hold_stops_a_moving_arm_within_a_small_overshoot():
    plant = Fr3Plant()
    plant.reset(HOME_Q, np.full(7, 0.2))
    plant.set_holding(True)
    q_stop = plant.position_rad.copy()
    peak = 0.0
    for _ in range(500):
        plant.step(ZERO_NM)
        peak = max(peak, np.abs(plant.position_rad - q_stop).max())
    assert peak < 0.01 and np.abs(plant.velocity_rad_s).max() < 1e-2
