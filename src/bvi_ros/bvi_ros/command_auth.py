"""Authentication of /atr/torque_command (ROS-free): only the loop's own controller may command the rotor.

DDS Security is not available in the Fast DDS wheels this project runs on, so any process on the ROS
domain can publish an AtrCommand. This is the application-layer guard (docs/WIRE.md, "Command
authentication"):

- a per-run key file, written by the launcher with mode 0600 in a fresh private directory: 32 random
  bytes (hex) and a random run id;
- the controller signs every command: HMAC-SHA256 with that key over every field of the AtrCommand
  except `auth_tag` (header stamp and frame, control_step, azimuths, radii, torques, u, limited, note,
  run_id, sequence), serialised deterministically (field name, then the value struct-packed
  little-endian, lengths first), with `sequence` strictly increasing;
- the rotor verifies before applying: a wrong or missing tag, another run's id, or a sequence not
  greater than the last accepted one (replayed or reordered) is dropped, with a one-line reason.

Works on any object with the message's attributes (an rclpy AtrCommand, or a SimpleNamespace in tests).

    python -m bvi_ros.command_auth new [DIR]   write a new key file (in DIR, or a fresh private folder)
"""
import hashlib
import hmac
import os
import re
import secrets
import stat
import struct
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

KEY_BYTES = 32
TAG_BYTES = 32  # HMAC-SHA256
RUN_ID_BYTES = 16
KEY_FILE_NAME = "command.key"
DOMAIN = b"bvi/atr/torque_command/hmac-sha256/v1\0"  # binds a tag to this purpose and encoding
# Every field of bvi_msgs/msg/AtrCommand except auth_tag, in the message's order, with its wire type.
SIGNED_FIELDS = (("header.stamp.sec", "int32"), ("header.stamp.nanosec", "uint32"), ("header.frame_id", "string"),
                 ("control_step", "uint32"), ("azimuth_rad", "float64[]"), ("actuator_radius_m", "float64[]"),
                 ("torque_nm", "float64[]"), ("u_rad", "float64[]"), ("u_labels", "string[]"), ("limited", "bool"),
                 ("note", "string"),
                 ("run_id", "string"), ("sequence", "uint64"))
TAG_FIELD = "auth_tag"
_SCALAR_FORMATS = {"int32": "<i", "uint32": "<I", "uint64": "<Q", "bool": "<?", "float64": "<d"}
# The identification action (bvi_msgs/action/EvaluateControl) under the same run key: the controller signs each
# goal (the request, with a fresh nonce), the worker signs its result (the response) over the goal's fields and
# its own, so a process that merely serves a worker action cannot feed the database, nor use the workers.
REQUEST_DOMAIN = b"bvi/evaluate_control/request/hmac-sha256/v1\0"
RESPONSE_DOMAIN = b"bvi/evaluate_control/response/hmac-sha256/v1\0"
REQUEST_FIELDS = (("case_key", "string"), ("case_index", "uint32"), ("model", "string"), ("u_rad", "float64[]"),
                  ("u_labels", "string[]"), ("run_id", "string"), ("nonce", "string"))
RESPONSE_FIELDS = tuple((f"request.{n}", k) for n, k in REQUEST_FIELDS) + (
    ("response.success", "bool"), ("response.message", "string"), ("response.worker_name", "string"),
    ("response.z_db", "float64[]"), ("response.z_labels", "string[]"), ("response.bvispl_db", "float64"), ("response.oaspl_db", "float64"),
    ("response.compute_s", "float64"))
_HEX = re.compile(r"^[0-9a-f]+$")


class CommandAuthError(ValueError):
    """A key file or a message layout this module refuses; the message says why."""


@dataclass(frozen=True)
class CommandKey:
    key: bytes
    run_id: str
    path: str = ""

    def __repr__(self):  # never print the key
        return f"CommandKey(run_id={self.run_id!r}, path={self.path!r})"


def check_layout(field_names) -> None:
    """The message's top-level fields must be exactly the signed ones plus auth_tag: a field added to
    AtrCommand.msg but not to SIGNED_FIELDS would travel unsigned, so it is refused here."""
    signed = {name.split(".")[0] for name, _ in SIGNED_FIELDS}
    names = set(field_names)
    unsigned = sorted(names - signed - {TAG_FIELD})
    missing = sorted((signed | {TAG_FIELD}) - names)
    if unsigned or missing:
        raise CommandAuthError(f"AtrCommand fields {sorted(names)} do not match the signed layout "
                               f"(unsigned: {unsigned}, missing: {missing}); update SIGNED_FIELDS")


# --- key files ---
def new_key() -> CommandKey:
    return CommandKey(secrets.token_bytes(KEY_BYTES), secrets.token_hex(RUN_ID_BYTES))


def write_key_file(directory=None, key: CommandKey = None) -> Path:
    """Write a key file with mode 0600; `directory` None: in a fresh private folder (mode 0700) of the
    temp dir. An existing file is never overwritten. Returns its path."""
    key = key or new_key()
    folder = Path(tempfile.mkdtemp(prefix="bvi_command_key_")) if directory is None else Path(directory)
    path = folder / KEY_FILE_NAME
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        os.fchmod(f.fileno(), 0o600)  # whatever the umask
        f.write("# bvi /atr/torque_command key (HMAC-SHA256): whoever can read this file can command the rotor\n"
                f"key {key.key.hex()}\nrun_id {key.run_id}\n")
    return path


def load_key_file(path) -> CommandKey:
    """Read a key file; refused (CommandAuthError naming the file) if missing, readable or writable by
    group or others, or not `key <64 hex>` and `run_id <hex>` lines."""
    path = Path(path)
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            raise CommandAuthError(f"key file {path}: not a regular file")
        if st.st_mode & 0o077:
            raise CommandAuthError(f"key file {path}: mode {stat.S_IMODE(st.st_mode):04o} lets group or others "
                                   "read or write it; it must be 0600 (chmod 600)")
        text = path.read_text()
    except OSError as exc:
        raise CommandAuthError(f"key file {path}: {exc.strerror or exc}") from None
    fields = {}
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            name, _, value = line.partition(" ")
            fields[name] = value.strip().lower()
    key, run_id = fields.get("key", ""), fields.get("run_id", "")
    if len(key) != 2 * KEY_BYTES or not _HEX.match(key):
        raise CommandAuthError(f"key file {path}: no 'key' line of {2 * KEY_BYTES} hex digits")
    if not run_id or not _HEX.match(run_id) or len(run_id) > 64:
        raise CommandAuthError(f"key file {path}: no 'run_id' line of hex digits")
    return CommandKey(bytes.fromhex(key), run_id, str(path))


# --- the signed bytes ---
def _get(msg, dotted: str):
    value = msg
    for part in dotted.split("."):
        value = getattr(value, part)
    return value


def _pack(name: str, kind: str, value) -> bytes:
    label = name.encode()
    head = struct.pack("<I", len(label)) + label
    if kind in _SCALAR_FORMATS:
        return head + struct.pack(_SCALAR_FORMATS[kind], value)
    if kind == "string":
        data = str(value).encode("utf-8")
        return head + struct.pack("<I", len(data)) + data
    if kind == "float64[]":
        values = [float(v) for v in value]
        return head + struct.pack(f"<I{len(values)}d", len(values), *values)
    if kind == "string[]":
        items = [str(v).encode("utf-8") for v in value]
        return head + struct.pack("<I", len(items)) + b"".join(struct.pack("<I", len(i)) + i for i in items)
    raise CommandAuthError(f"unknown field type {kind!r}")


def signed_bytes(msg, fields=SIGNED_FIELDS, domain=DOMAIN) -> bytes:
    """The deterministic serialisation of every signed field of msg (`fields` order, AtrCommand's by default)."""
    return domain + b"".join(_pack(name, kind, _get(msg, name)) for name, kind in fields)


def compute_tag(key: bytes, msg, fields=SIGNED_FIELDS, domain=DOMAIN) -> bytes:
    return hmac.new(key, signed_bytes(msg, fields, domain), hashlib.sha256).digest()


class ServiceAuth:
    """EvaluateControl under the run key (request = the action's goal, response = its result): sign_request
    and check_request on the worker, sign_response and check_response on the farm client. The check_* return '' (accepted) or a one-line reason. A request's
    nonce is accepted once by a worker (a replayed request is refused)."""

    def __init__(self, key: CommandKey, max_nonces: int = 100_000):
        self.key = key
        self._seen, self._max = set(), int(max_nonces)

    def sign_request(self, request):
        request.run_id, request.nonce = self.key.run_id, secrets.token_hex(16)
        request.auth_tag = compute_tag(self.key.key, request, REQUEST_FIELDS, REQUEST_DOMAIN)
        return request

    def check_request(self, request) -> str:
        if request.run_id != self.key.run_id:
            return f"request of run {request.run_id or '(none)'!r}, not this run's"
        tag = bytes(request.auth_tag or b"")
        if not hmac.compare_digest(tag, compute_tag(self.key.key, request, REQUEST_FIELDS, REQUEST_DOMAIN)):
            return "request without a valid tag of this run's key"
        if request.nonce in self._seen:
            return f"request nonce {request.nonce} already served (replayed)"
        if len(self._seen) >= self._max:
            self._seen.clear()
        self._seen.add(request.nonce)
        return ""

    def sign_response(self, request, response):
        response.auth_tag = compute_tag(self.key.key, SimpleNamespace(request=request, response=response),
                                        RESPONSE_FIELDS, RESPONSE_DOMAIN)
        return response

    def check_response(self, request, response) -> str:
        tag = bytes(response.auth_tag or b"")
        want = compute_tag(self.key.key, SimpleNamespace(request=request, response=response), RESPONSE_FIELDS,
                           RESPONSE_DOMAIN)
        return "" if hmac.compare_digest(tag, want) else "answer without a valid tag of this run's key"


class CommandSigner:
    """The controller's side: sign(msg) sets run_id, the next sequence (1, 2, ...) and auth_tag. Sign
    after every other field is final (the header stamp included)."""

    def __init__(self, key: CommandKey, field_names=None):
        if field_names is not None:
            check_layout(field_names)
        self.key = key
        self.sequence = 0

    def sign(self, msg):
        self.sequence += 1
        msg.run_id, msg.sequence = self.key.run_id, self.sequence
        setattr(msg, TAG_FIELD, compute_tag(self.key.key, msg))
        return msg


@dataclass(frozen=True)
class Verdict:
    ok: bool
    kind: str  # accepted | unsigned | bad_tag | wrong_run | stale_sequence | malformed
    reason: str  # one line


class CommandVerifier:
    """The rotor's side: check(msg) -> Verdict. The tag is checked first (constant-time compare), so
    the run id and sequence judged are authentic; the last accepted sequence advances only on acceptance."""

    def __init__(self, key: CommandKey, field_names=None):
        if field_names is not None:
            check_layout(field_names)
        self.key = key
        self.last_sequence = 0

    def check(self, msg) -> Verdict:
        tag = bytes(getattr(msg, TAG_FIELD, b"") or b"")
        if not tag:
            return Verdict(False, "unsigned", "unsigned command (empty auth_tag)")
        if len(tag) != TAG_BYTES:
            return Verdict(False, "bad_tag", f"auth_tag of {len(tag)} bytes (expected {TAG_BYTES})")
        try:
            expected = compute_tag(self.key.key, msg)
        except (struct.error, TypeError, ValueError, AttributeError) as exc:
            return Verdict(False, "malformed", f"fields not serialisable ({exc})")
        if not hmac.compare_digest(tag, expected):
            return Verdict(False, "bad_tag", "auth_tag does not match (another key, or a field changed after signing)")
        if msg.run_id != self.key.run_id:
            return Verdict(False, "wrong_run", f"run id {msg.run_id!r} is not this run's ({self.key.run_id!r})")
        if msg.sequence <= self.last_sequence:
            return Verdict(False, "stale_sequence", f"sequence {msg.sequence} not after the last accepted "
                                                    f"{self.last_sequence} (replayed or reordered)")
        self.last_sequence = int(msg.sequence)
        return Verdict(True, "accepted", f"sequence {msg.sequence} accepted")


class RejectLog:
    """Rate limit for the log of dropped commands: note() returns a line at most once per interval_s
    (the first one at once), with the count of those dropped since the last line."""

    def __init__(self, interval_s: float = 10.0, clock=time.monotonic):
        self.interval_s, self.clock = interval_s, clock
        self.total = 0
        self._since = 0
        self._last = None

    def note(self, control_step, reason: str):
        self.total += 1
        self._since += 1
        now = self.clock()
        if self._last is not None and now - self._last < self.interval_s:
            return None
        line = (f"dropped /atr/torque_command (control step {control_step}): {reason}; {self._since} dropped "
                f"since the last such line, {self.total} in all (at most one line per {self.interval_s:g} s)")
        self._last, self._since = now, 0
        return line


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "new" or len(argv) > 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    try:
        print(write_key_file(argv[1] if len(argv) == 2 else None))
    except OSError as exc:
        print(f"bvi_ros.command_auth: cannot write the key file: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
