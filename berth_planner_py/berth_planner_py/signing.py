"""Signed plans: only the planner holding the private key can steer a follower
(docs/ros_interface.md, "Signed plans"; docs/decisions.md, "Who may steer").

A plan's ``signature`` block names the key (``key_id``), a ``sequence`` number that grows
with every plan the key signs, and the Ed25519 signature of the plan's canonical JSON with
the block's ``value`` left out. What is signed is the validated message, re-serialised: a
follower verifies exactly the content it will use, whatever spacing or key order the text
on the wire had. Keys are PEM files: the private key PKCS#8, the public keys
SubjectPublicKeyInfo; a trusted-keys file may hold several public keys.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from berth_msgs_json import Plan

from .errors import InputError

PRIVATE_KEY_FILE = "planner_key.pem"
PUBLIC_KEY_FILE = "planner_key.pub.pem"
_PEM_END = b"-----END PUBLIC KEY-----"


def canonical_bytes(plan: Plan) -> bytes:
    """The bytes a plan's signature covers: its JSON with sorted keys, compact, ASCII,
    without ``signature.value`` (``key_id`` and ``sequence`` included)."""
    data = plan.to_dict()
    block = data.get("signature")
    if block is not None:
        data["signature"] = {k: v for k, v in block.items() if k != "value"}
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def key_id(public: Ed25519PublicKey) -> str:
    """A key's id: the first 16 hex digits of SHA-256 of its 32 raw bytes."""
    raw = public.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)
    return hashlib.sha256(raw).hexdigest()[:16]


def public_pem(public: Ed25519PublicKey) -> bytes:
    """A public key as PEM (SubjectPublicKeyInfo)."""
    return public.public_bytes(
        serialization.Encoding.PEM, serialization.PublicFormat.SubjectPublicKeyInfo
    )


def write_key_pair(directory: str | Path) -> tuple[Path, Path]:
    """Make a new Ed25519 key pair in ``directory``: (private key file, mode 0600; public
    key file). Refuses to overwrite an existing private key (InputError)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    private_path, public_path = out / PRIVATE_KEY_FILE, out / PUBLIC_KEY_FILE
    if private_path.exists():
        raise InputError("out", f"{private_path} exists already; not overwriting a key")
    key = Ed25519PrivateKey.generate()
    pem = key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )
    fd = os.open(private_path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(pem)
    public_path.write_bytes(public_pem(key.public_key()))
    return private_path, public_path


def _read(path: str | Path, field_name: str) -> bytes:
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise InputError(field_name, f"cannot read {path}: {exc.strerror or exc}") from None


@dataclass
class PlanSigner:
    """Signs plans with one private key. ``sequence`` starts at the wall clock in
    microseconds, so a restarted planner (same key) continues above its old numbers as
    long as it signs fewer than a million plans a second and the clock is not set back."""

    private: Ed25519PrivateKey
    sequence: int = field(default_factory=lambda: time.time_ns() // 1000)

    @cached_property
    def key_id(self) -> str:
        """The id of this signer's key (``key_id``)."""
        return key_id(self.private.public_key())

    def sign(self, plan: Plan) -> Plan:
        """``plan`` with a new signature block (the next sequence number)."""
        self.sequence += 1
        data = plan.to_dict()
        data["signature"] = {"key_id": self.key_id, "sequence": self.sequence, "value": "-"}
        unsigned = Plan.from_dict(data)
        value = self.private.sign(canonical_bytes(unsigned))
        data["signature"]["value"] = base64.b64encode(value).decode("ascii")
        return Plan.from_dict(data)


def load_signer(path: str | Path) -> PlanSigner:
    """The signer of the Ed25519 private key in PEM file ``path`` (InputError
    ``signing_key`` naming the reason when it is unreadable or not such a key)."""
    pem = _read(path, "signing_key")
    try:
        key = serialization.load_pem_private_key(pem, password=None)
    except (ValueError, TypeError) as exc:
        raise InputError("signing_key", f"{path} is not an unencrypted PEM key: {exc}") from None
    if not isinstance(key, Ed25519PrivateKey):
        raise InputError("signing_key", f"{path} holds a {type(key).__name__}, not Ed25519")
    return PlanSigner(key)


@dataclass
class PlanVerifier:
    """Accepts plans signed by its trusted keys, each key's sequence numbers increasing."""

    keys: dict[str, Ed25519PublicKey]
    last: dict[str, int] = field(default_factory=dict)  # last accepted sequence per key

    def check(self, plan: Plan) -> tuple[str, int]:
        """(key id, sequence) of a plan signed by a trusted key with a sequence above the
        last accepted one; InputError ``signature`` naming the reason otherwise. Call
        :meth:`accept` once the plan is taken."""
        sig = plan.signature
        if sig is None:
            raise InputError("signature", "the plan is not signed; only signed plans are taken")
        public = self.keys.get(sig.key_id)
        if public is None:
            raise InputError("signature", f"key {sig.key_id!r} is not a trusted key")
        try:
            value = base64.b64decode(sig.value, validate=True)
            public.verify(value, canonical_bytes(plan))
        except (ValueError, InvalidSignature):
            raise InputError(
                "signature", f"does not match the plan's content (key {sig.key_id})"
            ) from None
        last = self.last.get(sig.key_id)
        if last is not None and sig.sequence <= last:
            raise InputError(
                "signature",
                f"sequence {sig.sequence} is not above the last one taken ({last}): a replay",
            )
        return sig.key_id, sig.sequence

    def accept(self, key: str, sequence: int) -> None:
        """Remember that the plan of (``key``, ``sequence``) was taken."""
        self.last[key] = max(sequence, self.last.get(key, sequence))


def load_verifier(path: str | Path) -> PlanVerifier:
    """A verifier trusting the Ed25519 public keys in PEM file ``path`` (one or more
    blocks); InputError ``trusted_keys`` naming the reason when there is none or one is
    not an Ed25519 public key."""
    text = _read(path, "trusted_keys")
    keys: dict[str, Ed25519PublicKey] = {}
    for block in text.split(_PEM_END)[:-1]:
        try:
            public = serialization.load_pem_public_key(block + _PEM_END)
        except ValueError as exc:
            raise InputError("trusted_keys", f"{path}: not a PEM public key ({exc})") from None
        if not isinstance(public, Ed25519PublicKey):
            raise InputError("trusted_keys", f"{path}: a {type(public).__name__}, not Ed25519")
        keys[key_id(public)] = public
    if not keys:
        raise InputError("trusted_keys", f"{path} holds no PEM public key")
    return PlanVerifier(keys)


def verifier_of(signer: PlanSigner) -> PlanVerifier:
    """A verifier trusting the signer's own key (e.g. a planner reading its plans back)."""
    public = signer.private.public_key()
    return PlanVerifier({key_id(public): public})
