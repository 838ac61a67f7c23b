"""bvi_ros.command_auth without ROS: a signed command is accepted; a changed torque sample, control step or
stamp, another key, a replayed or reordered sequence and another run's id are each rejected with their
own reason; key files are 0600 in a private folder, and a key file others can read is refused."""
import os
import stat
from types import SimpleNamespace

import pytest

from bvi_ros import command_auth as ca


def _command(step=3, torque=None):
    header = SimpleNamespace(stamp=SimpleNamespace(sec=12, nanosec=345), frame_id="rotor_hub")
    return SimpleNamespace(header=header, control_step=step, azimuth_rad=[0.0, 1.0, 2.0],
                           actuator_radius_m=[1.5, 1.8], torque_nm=torque or [0.1, -0.2, 0.3, 4.0, 5.0, -6.0],
                           u_rad=[0.001] * 8, u_labels=[f"u{i}" for i in range(8)], limited=False, note="step", run_id="", sequence=0, auth_tag=b"")


@pytest.fixture
def key():
    return ca.new_key()


def test_signed_command_accepted(key):
    msg = ca.CommandSigner(key).sign(_command())
    assert msg.run_id == key.run_id and msg.sequence == 1 and len(msg.auth_tag) == ca.TAG_BYTES
    verdict = ca.CommandVerifier(key).check(msg)
    assert verdict.ok and verdict.kind == "accepted", verdict


@pytest.mark.parametrize("change", ["torque sample", "control_step", "stamp", "frame", "note", "limited",
                                    "run_id", "sequence", "u label"])
def test_a_field_changed_after_signing_is_rejected(key, change):
    msg = ca.CommandSigner(key).sign(_command())
    if change == "torque sample":
        msg.torque_nm = list(msg.torque_nm)
        msg.torque_nm[4] = 1e6
    elif change == "control_step":
        msg.control_step += 1
    elif change == "stamp":
        msg.header.stamp.nanosec += 1
    elif change == "frame":
        msg.header.frame_id = "elsewhere"
    elif change == "note":
        msg.note += "!"
    elif change == "limited":
        msg.limited = True
    elif change == "run_id":
        msg.run_id = ca.new_key().run_id
    elif change == "sequence":
        msg.sequence = 7
    elif change == "u label":  # a relabelled input: the same numbers would mean another window
        msg.u_labels = list(msg.u_labels)
        msg.u_labels[0] = "u9"
    verdict = ca.CommandVerifier(key).check(msg)
    assert not verdict.ok and verdict.kind == "bad_tag", verdict
    assert "does not match" in verdict.reason and "\n" not in verdict.reason


def test_wrong_key_unsigned_and_short_tag_rejected(key):
    other = ca.CommandKey(ca.new_key().key, key.run_id)  # same run id, another key
    verifier = ca.CommandVerifier(key)
    v = verifier.check(ca.CommandSigner(other).sign(_command()))
    assert (v.ok, v.kind) == (False, "bad_tag"), v
    v = verifier.check(_command())
    assert (v.ok, v.kind) == (False, "unsigned") and "unsigned" in v.reason, v
    msg = ca.CommandSigner(key).sign(_command())
    msg.auth_tag = msg.auth_tag[:16]
    v = verifier.check(msg)
    assert (v.ok, v.kind) == (False, "bad_tag") and "16 bytes" in v.reason, v
    assert verifier.last_sequence == 0  # nothing accepted


def test_wrong_run_id_rejected(key):
    """Signed with the right key for another run (a key file reused): the tag is good, the run is not."""
    other_run = ca.CommandKey(key.key, ca.new_key().run_id)
    v = ca.CommandVerifier(key).check(ca.CommandSigner(other_run).sign(_command()))
    assert (v.ok, v.kind) == (False, "wrong_run"), v
    assert other_run.run_id in v.reason and key.run_id in v.reason


def test_replayed_and_reordered_sequences_rejected(key):
    signer, verifier = ca.CommandSigner(key), ca.CommandVerifier(key)
    first, second, third = (signer.sign(_command(step=s)) for s in (1, 2, 3))
    assert verifier.check(first).ok
    replay = verifier.check(first)
    assert (replay.ok, replay.kind) == (False, "stale_sequence") and "sequence 1 not after" in replay.reason
    assert verifier.check(third).ok
    late = verifier.check(second)  # arrives after 3: reordered
    assert (late.ok, late.kind) == (False, "stale_sequence"), late
    assert "sequence 2 not after the last accepted 3" in late.reason
    assert verifier.last_sequence == 3


def test_serialisation_is_deterministic_and_covers_every_field(key):
    a, b = _command(), _command()
    assert ca.signed_bytes(a) == ca.signed_bytes(b)
    b.azimuth_rad = [0.0, 1.0, 2.0 + 1e-15]
    assert ca.signed_bytes(a) != ca.signed_bytes(b)
    # moving a value from one array to the next changes the bytes (lengths are signed)
    c = _command()
    c.azimuth_rad, c.actuator_radius_m = [0.0, 1.0], [2.0, 1.5, 1.8]
    assert ca.signed_bytes(a) != ca.signed_bytes(c)


def test_layout_check_refuses_an_unsigned_field():
    names = [n.split(".")[0] for n, _ in ca.SIGNED_FIELDS] + ["auth_tag"]
    ca.check_layout(names)
    with pytest.raises(ca.CommandAuthError, match="unsigned: \\['gain'\\]"):
        ca.check_layout(names + ["gain"])
    with pytest.raises(ca.CommandAuthError, match="missing"):
        ca.check_layout([n for n in names if n != "sequence"])


def test_key_file_mode_0600_in_a_private_folder_and_round_trip(tmp_path):
    old = os.umask(0o022)
    try:
        path = ca.write_key_file()
    finally:
        os.umask(old)
    try:
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
        assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
        key = ca.load_key_file(path)
        assert len(key.key) == ca.KEY_BYTES and len(key.run_id) == 2 * ca.RUN_ID_BYTES
        assert key.key.hex() not in repr(key)
        second = ca.write_key_file()
        assert ca.load_key_file(second).key != key.key  # a new key every time
        second.unlink()
        second.parent.rmdir()
        with pytest.raises(FileExistsError):
            ca.write_key_file(path.parent)  # never overwritten
    finally:
        path.unlink()
        path.parent.rmdir()


def test_key_file_others_can_read_or_malformed_is_refused(tmp_path):
    path = ca.write_key_file(tmp_path)
    path.chmod(0o644)
    with pytest.raises(ca.CommandAuthError, match="mode 0644"):
        ca.load_key_file(path)
    path.chmod(0o600)
    ca.load_key_file(path)
    bad = tmp_path / "bad.key"
    bad.write_text("key abcd\nrun_id 01\n")
    bad.chmod(0o600)
    with pytest.raises(ca.CommandAuthError, match="64 hex"):
        ca.load_key_file(bad)
    with pytest.raises(ca.CommandAuthError, match="No such file"):
        ca.load_key_file(tmp_path / "missing.key")


def test_reject_log_at_most_one_line_per_interval_with_a_count():
    now = [100.0]
    log = ca.RejectLog(10.0, clock=lambda: now[0])
    first = log.note(5, "unsigned command (empty auth_tag)")
    assert first and "control step 5" in first and "1 dropped" in first and "\n" not in first
    assert [log.note(5, "x") for _ in range(4)] == [None] * 4
    now[0] += 10.0
    line = log.note(6, "auth_tag does not match")
    assert line and "5 dropped since the last such line, 6 in all" in line
    assert log.total == 6


# --- the identification service under the run key (ServiceAuth) ---
def _request(**kw):
    from types import SimpleNamespace
    base = dict(case_key="rotor-abc@code-1", case_index=3, model="torsion_only", u_rad=[0.0, 0.0035, 0.0],
                u_labels=["a", "b", "c"], run_id="", nonce="", auth_tag=b"")
    base.update(kw)
    return SimpleNamespace(**base)


def _response(**kw):
    from types import SimpleNamespace
    base = dict(success=True, message="ok", worker_name="w1", z_db=[101.5, 99.25], z_labels=["m.bpf6", "m.bpf7"],
                bvispl_db=104.0, oaspl_db=113.0, compute_s=8.5, auth_tag=b"")
    base.update(kw)
    return SimpleNamespace(**base)


def test_service_request_signed_checked_once_and_bound_to_its_fields():
    from bvi_ros.command_auth import ServiceAuth, new_key
    key = new_key()
    client, worker = ServiceAuth(key), ServiceAuth(key)
    req = client.sign_request(_request())
    assert req.run_id == key.run_id and len(req.nonce) == 32 and len(req.auth_tag) == 32
    assert worker.check_request(req) == ""
    assert "replayed" in worker.check_request(req)  # the same nonce again
    other = client.sign_request(_request())
    assert other.nonce != req.nonce and worker.check_request(other) == ""
    tampered = client.sign_request(_request())
    tampered.u_rad = [0.0, 0.1, 0.0]
    assert "valid tag" in worker.check_request(tampered)
    relabelled = client.sign_request(_request())
    relabelled.u_labels = ["b", "a", "c"]
    assert "valid tag" in worker.check_request(relabelled)
    foreign = ServiceAuth(new_key()).sign_request(_request())
    assert "not this run's" in worker.check_request(foreign)
    assert "not this run's" in worker.check_request(_request())  # unsigned


def test_service_response_tag_covers_the_request_and_the_answer():
    from bvi_ros.command_auth import ServiceAuth, new_key
    key = new_key()
    auth = ServiceAuth(key)
    req = auth.sign_request(_request())
    resp = auth.sign_response(req, _response())
    assert auth.check_response(req, resp) == ""
    for field, value in (("z_db", [101.5, 99.0]), ("z_labels", ["m.bpf7", "m.bpf6"]), ("bvispl_db", 104.5), ("success", False), ("message", "x")):
        bad = _response(**{field: value}, auth_tag=resp.auth_tag)
        assert "valid tag" in auth.check_response(req, bad), field
    other_req = auth.sign_request(_request(case_index=4))  # an answer moved to another request
    assert "valid tag" in auth.check_response(other_req, resp)
    assert "valid tag" in auth.check_response(req, _response())  # unsigned
    assert "valid tag" in ServiceAuth(new_key()).check_response(req, resp)  # another run's key

