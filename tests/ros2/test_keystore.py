"""`live-bt keystore`: an SROS2 keystore in sros2's layout, its certificates and signed policies, and --enclave."""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from live_bt.cli import main

pytest.importorskip("cryptography", reason="cryptography missing: pip install 'live-bt[ros]'")

ENCLAVES = ("live_bt/server", "live_bt/sim_ros", "live_bt/robots/a1", "live_bt/robots/hsr")


@pytest.fixture(scope="module")
def keystore(tmp_path_factory):
    root = tmp_path_factory.mktemp("keystore") / "ks"
    assert main(["keystore", str(root), "live_short", "--domain", "7"]) == 0
    return root


def _topics(perms: Path, kind: str) -> set[str]:
    tree = ET.parse(perms)
    return {t.text for t in tree.getroot().iter("topic") if t.text and kind in _parents(tree, t)}


def _parents(tree, node) -> str:
    parent = {c: p for p in tree.iter() for c in p}
    names = []
    while node in parent:
        node = parent[node]
        names.append(node.tag)
    return "/".join(names)


def test_layout_is_sros2s(keystore):
    for f in ("public/ca.cert.pem", "private/ca.key.pem", "enclaves/governance.xml", "enclaves/governance.p7s"):
        assert (keystore / f).is_file(), f
    for role in ("identity_ca", "permissions_ca"):
        assert (keystore / "public" / f"{role}.cert.pem").resolve() == (keystore / "public/ca.cert.pem").resolve()
        assert (keystore / "private" / f"{role}.key.pem").resolve() == (keystore / "private/ca.key.pem").resolve()
    for enclave in ENCLAVES:
        d = keystore / "enclaves" / enclave
        for f in ("cert.pem", "key.pem", "permissions.xml", "permissions.p7s", "governance.p7s",
                  "identity_ca.cert.pem", "permissions_ca.cert.pem"):
            assert (d / f).is_file(), f"{enclave}/{f}"      # symlinks resolve
        assert (d / "key.pem").stat().st_mode & 0o077 == 0, "private keys are not readable by others"
    assert (keystore / "private/ca.key.pem").stat().st_mode & 0o077 == 0
    assert main(["keystore", str(keystore), "live_short"]) == 2, "an existing keystore is not overwritten"


def test_certificates_chain_to_the_ca_and_name_their_enclave(keystore):
    from cryptography import x509
    from cryptography.x509.oid import NameOID

    ca = x509.load_pem_x509_certificate((keystore / "public/ca.cert.pem").read_bytes())
    for enclave in ENCLAVES:
        d = keystore / "enclaves" / enclave
        cert = x509.load_pem_x509_certificate((d / "cert.pem").read_bytes())
        cert.verify_directly_issued_by(ca)
        cn = cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value
        assert cn == "/" + enclave
        grant = ET.parse(d / "permissions.xml").getroot().find("permissions/grant")
        assert grant.get("name") == cn and grant.findtext("subject_name") == f"CN={cn}"
        assert grant.findtext("default") == "DENY" and grant.findtext("allow_rule/domains/id") == "7"


def test_each_robot_may_publish_only_its_own_topics(keystore):
    a1 = keystore / "enclaves/live_bt/robots/a1/permissions.xml"
    pub = _topics(a1, "publish")
    assert {"rt/a1/pose", "rt/a1/fov", "rt/search_server/request"} <= pub
    assert not any(t.startswith(("rt/hsr/", "rq/hsr/")) for t in pub), pub
    assert "rt/search_map" not in pub and "rt/a1/global_plan" not in pub, "server topics are the server's"
    assert {"rt/a1/global_plan", "rt/hsr/pose"} <= _topics(a1, "subscribe")
    server = _topics(keystore / "enclaves/live_bt/server/permissions.xml", "publish")
    assert {"rt/a1/global_plan", "rt/hsr/global_plan", "rt/search_server/status"} <= server
    assert "rt/a1/pose" not in server
    gov = ET.parse(keystore / "enclaves/governance.xml").getroot()
    rule = gov.find("domain_access_rules/domain_rule")
    assert rule.findtext("allow_unauthenticated_participants") == "false"
    assert rule.findtext("enable_join_access_control") == "true"


def test_policies_are_signed_by_the_permissions_ca(keystore):
    if shutil.which("openssl") is None:
        pytest.skip("the openssl command is not installed: S/MIME signatures not checked")
    for signed, doc in [(keystore / "enclaves/governance.p7s", keystore / "enclaves/governance.xml")] + [
            (keystore / "enclaves" / e / "permissions.p7s", keystore / "enclaves" / e / "permissions.xml")
            for e in ENCLAVES]:
        out = subprocess.run(["openssl", "smime", "-verify", "-in", str(signed), "-text",
                              "-CAfile", str(keystore / "public/permissions_ca.cert.pem")],
                             capture_output=True, check=False)
        assert out.returncode == 0, out.stderr.decode()
        assert out.stdout.replace(b"\r\n", b"\n") == doc.read_bytes()


def test_xml_against_the_dds_security_schemas():
    pytest.skip("the OMG DDS Security XSDs (omg_shared_ca_governance.xsd, omg_shared_ca_permissions.xsd) ship "
                "with sros2, which no package installable here provides; the documents are checked for their "
                "structure above instead")


def test_an_enclave_without_a_keystore_is_a_clear_error(monkeypatch):
    pytest.importorskip("rclpy", reason="rclpy missing: pip install 'live-bt[ros]'")
    from live_bt.errors import LiveBtError
    from live_bt.ros2.ros_node import RosNode

    monkeypatch.delenv("ROS_SECURITY_KEYSTORE", raising=False)
    with pytest.raises(LiveBtError, match="set ROS_SECURITY_KEYSTORE"):
        RosNode("live_bt_search_server", enclave="/live_bt/server")


def test_a_process_starts_in_its_enclave_where_the_middleware_has_security(keystore, monkeypatch):
    from live_bt.testing.ros_standins import need_private_dds

    need_private_dds()
    from live_bt.errors import LiveBtError
    from live_bt.ros2.ros_node import RosNode

    monkeypatch.setenv("ROS_SECURITY_KEYSTORE", str(keystore))
    monkeypatch.setenv("ROS_SECURITY_ENABLE", "true")
    monkeypatch.setenv("ROS_SECURITY_STRATEGY", "Enforce")
    try:
        node = RosNode("live_bt_search_server", enclave="/live_bt/server", domain_id=7)
    except LiveBtError as exc:
        if "cannot enforce SROS2" in str(exc):
            pytest.skip(f"this RMW build has no DDS security: {exc}")
        raise
    try:
        assert node.context.ok()
    finally:
        node.close()
