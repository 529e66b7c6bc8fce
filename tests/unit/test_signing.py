"""Signed plans (signing.py): a follower takes a plan only when a trusted key signed
exactly its content, with a sequence number above the last one it took."""

from __future__ import annotations

import json
import stat

import pytest

from berth_msgs_json import Plan, decode, encode
from berth_msgs_json.examples import example_plan
from berth_planner_py.errors import InputError
from berth_planner_py.signing import (
    load_signer,
    load_verifier,
    verifier_of,
    write_key_pair,
)


@pytest.fixture(scope="module")
def keys(tmp_path_factory):
    return write_key_pair(tmp_path_factory.mktemp("keys"))


@pytest.fixture
def signed(keys):
    signer = load_signer(keys[0])
    return signer, signer.sign(example_plan())


def _refusal(verifier, plan) -> str:
    with pytest.raises(InputError) as err:
        verifier.check(plan)
    assert err.value.field == "signature"
    return err.value.reason


def test_a_signed_plan_survives_the_wire_and_is_taken_once(keys, signed):
    signer, plan = signed
    verifier = load_verifier(keys[1])
    # other spacing and key order on the wire: the validated content is what is signed
    text = json.dumps(json.loads(encode(plan)), indent=3, sort_keys=False)
    received = decode(text, Plan)
    key, sequence = verifier.check(received)
    assert key == signer.key_id and sequence == signer.sequence
    verifier.accept(key, sequence)
    assert "a replay" in _refusal(verifier, received)
    assert verifier.check(signer.sign(example_plan()))[1] == sequence + 1


def test_unsigned_forged_and_altered_plans_are_refused(keys, signed, tmp_path):
    _, plan = signed
    verifier = load_verifier(keys[1])
    assert "not signed" in _refusal(verifier, example_plan())
    forger = load_signer(write_key_pair(tmp_path / "forger")[0])
    assert "not a trusted key" in _refusal(verifier, forger.sign(example_plan()))
    data = plan.to_dict()
    data["commands"]["n_bt"] = [v + 1.0 for v in data["commands"]["n_bt"]]
    assert "does not match" in _refusal(verifier, Plan.from_dict(data))
    bumped = plan.to_dict()
    bumped["signature"]["sequence"] += 10**6  # the sequence is signed too
    assert "does not match" in _refusal(verifier, Plan.from_dict(bumped))
    swapped = plan.to_dict()
    swapped["signature"]["value"] = forger.sign(example_plan()).signature.value
    assert "does not match" in _refusal(verifier, Plan.from_dict(swapped))
    not_base64 = plan.to_dict()
    not_base64["signature"]["value"] = "%%%"
    assert "does not match" in _refusal(verifier, Plan.from_dict(not_base64))


def test_a_restarted_signer_continues_above_its_old_sequence(keys):
    first = load_signer(keys[0])
    old = first.sign(example_plan())
    verifier = verifier_of(first)
    verifier.accept(*verifier.check(old))
    again = load_signer(keys[0])  # the planner process started again, same key
    assert verifier.check(again.sign(example_plan()))[1] > old.signature.sequence


def test_key_files_private_key_private_and_bad_files_named(keys, tmp_path):
    private, public = keys
    assert stat.S_IMODE(private.stat().st_mode) == 0o600
    with pytest.raises(InputError, match="exists already"):
        write_key_pair(private.parent)
    with pytest.raises(InputError) as err:
        load_signer(tmp_path / "missing.pem")
    assert err.value.field == "signing_key" and err.value.reason.startswith("cannot read")
    with pytest.raises(InputError) as err:
        load_signer(public)  # a public key where the private one belongs
    assert err.value.field == "signing_key"
    junk = tmp_path / "junk.pem"
    junk.write_text("not a key\n")
    with pytest.raises(InputError, match="no PEM public key") as err:
        load_verifier(junk)
    assert err.value.field == "trusted_keys"


def test_a_trusted_keys_file_may_hold_several_keys(keys, tmp_path):
    other = write_key_pair(tmp_path / "other")
    both = tmp_path / "trusted.pem"
    both.write_bytes(keys[1].read_bytes() + other[1].read_bytes())
    verifier = load_verifier(both)
    assert len(verifier.keys) == 2
    for private in (keys[0], other[0]):
        verifier.check(load_signer(private).sign(example_plan()))
