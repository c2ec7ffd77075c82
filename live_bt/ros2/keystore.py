"""``live-bt keystore DIR MISSION``: an SROS2 keystore for a mission (CA, one enclave per process, signed policies).

The layout is sros2's (``ros2 security create_keystore`` / ``create_enclave``): ``public/`` and
``private/`` hold one self-signed CA that is both identity and permissions CA, ``enclaves/`` holds
the signed governance and, per enclave, its key and certificate, the CA certificates, and
``permissions.xml`` with its S/MIME-signed ``permissions.p7s``. Enclaves: ``/live_bt/server``,
``/live_bt/sim_ros`` and ``/live_bt/robots/<name>`` for every robot of the mission, each allowed only
its own topics (DDS names: ``rt/<topic>``, ``rq/<service>Request``, ``rr/<service>Reply``). Keys are
EC P-256 and signatures SHA-256, as sros2 makes them, written with the ``cryptography`` package.
"""

from __future__ import annotations

import datetime
import os
from pathlib import Path
from xml.sax.saxutils import escape

from ..errors import LiveBtError

GOVERNANCE_NS = "http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd"
PERMISSIONS_NS = "http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd"
SERVER_ENCLAVE = "/live_bt/server"
SIM_ENCLAVE = "/live_bt/sim_ros"
VALID_DAYS = 3650
# what every ROS 2 node uses: rosout, parameter events, the rmw discovery topic, its own parameter and
# type-description services (live_bt node names start with live_bt_)
ROS_BASICS = ["rt/rosout", "rt/parameter_events", "ros_discovery_info"]
NODE_SERVICES = ["rq/live_bt_*Request", "rr/live_bt_*Reply"]
NAV_LEAVES = ["amcl_pose", "scan", "detected_objects", "bumper", "runstop_button", "fallen"]


def robot_enclave(name: str) -> str:
    return f"/live_bt/robots/{name}"


def _crypto():
    # cryptography: only `live-bt keystore` signs anything; imported on use
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.hazmat.primitives.serialization import pkcs7
    from cryptography.x509.oid import NameOID

    return x509, hashes, serialization, ec, pkcs7, NameOID


def _write(path: Path, data: bytes, private: bool = False) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600 if private else 0o644)
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)


def _link(path: Path, target: str) -> None:
    if path.is_symlink() or path.exists():
        path.unlink()
    path.symlink_to(target)


def _cert(subject: str, key, issuer_name, issuer_key, ca: bool):
    x509, hashes, _ser, _ec, _pk, NameOID = _crypto()
    now = datetime.datetime.now(datetime.UTC)
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, subject)])
    builder = (x509.CertificateBuilder().subject_name(name).issuer_name(issuer_name or name)
               .public_key(key.public_key()).serial_number(x509.random_serial_number())
               .not_valid_before(now - datetime.timedelta(minutes=5))
               .not_valid_after(now + datetime.timedelta(days=VALID_DAYS))
               .add_extension(x509.BasicConstraints(ca=ca, path_length=1 if ca else None), critical=True))
    return builder.sign(issuer_key or key, hashes.SHA256())


def _smime(data: bytes, cert, key) -> bytes:
    _x509, hashes, serialization, _ec, pkcs7, _oid = _crypto()
    return (pkcs7.PKCS7SignatureBuilder().set_data(data).add_signer(cert, key, hashes.SHA256())
            .sign(serialization.Encoding.SMIME, [pkcs7.PKCS7Options.DetachedSignature, pkcs7.PKCS7Options.Text]))


def governance_xml(domain: int) -> str:
    """Join access control on, discovery and liveliness encrypted, every topic access-controlled and encrypted."""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="{GOVERNANCE_NS}">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id>{domain}</id>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"""


def enclave_topics(team: list[str]) -> dict[str, tuple[list[str], list[str]]]:
    """Enclave -> (DDS topics it may publish, topics it may subscribe to); patterns use fnmatch wildcards."""
    def rt(*topics: str) -> list[str]:
        return [f"rt/{t.lstrip('/')}" for t in topics]
    out: dict[str, tuple[list[str], list[str]]] = {}
    robot_inputs = [f"{n}/{leaf}" for n in team for leaf in ("pose", "fov", "inspection_regions")]
    out[SERVER_ENCLAVE] = (
        rt(*[f"{n}/{leaf}" for n in team for leaf in ("global_plan", "priority_waypoint")], "search_map",
           "inspection_regions", "search_server/status"),
        rt("search_server/request", "clock", *robot_inputs))      # the robots' topics: to see who publishes
    nav_out = [f"{n}/{leaf}" for n in team for leaf in NAV_LEAVES] + [f"{n}/navigate_to_pose/_action/*" for n in team]
    out[SIM_ENCLAVE] = (
        rt("clock", *nav_out) + [f"rr/{n}/navigate_to_pose/_action/*Reply" for n in team],
        rt("search_server/status", *[f"{n}/goal_pose" for n in team])
        + [f"rq/{n}/navigate_to_pose/_action/*Request" for n in team])
    for n in team:
        mates = [m for m in team if m != n]
        out[robot_enclave(n)] = (
            rt(f"{n}/pose", f"{n}/fov", f"{n}/inspection_regions", "detections", "search_server/request",
               f"{n}/goal_pose") + [f"rq/{n}/navigate_to_pose/_action/*Request"],
            rt("clock", f"{n}/global_plan", f"{n}/priority_waypoint", "search_server/status", "search_map",
               "inspection_regions", *[f"{n}/{leaf}" for leaf in NAV_LEAVES], f"{n}/navigate_to_pose/_action/*",
               *[f"{m}/{leaf}" for m in mates for leaf in ("pose", "fov")])
            + [f"rr/{n}/navigate_to_pose/_action/*Reply"])
    return out


def permissions_xml(enclave: str, publish: list[str], subscribe: list[str], domain: int,
                    not_before: datetime.datetime, not_after: datetime.datetime) -> str:
    def topics(items: list[str]) -> str:
        return "\n".join(f"              <topic>{escape(t)}</topic>" for t in items)
    fmt = "%Y-%m-%dT%H:%M:%S"
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="{PERMISSIONS_NS}">
  <permissions>
    <grant name="{escape(enclave)}">
      <subject_name>CN={escape(enclave)}</subject_name>
      <validity>
        <not_before>{not_before.strftime(fmt)}</not_before>
        <not_after>{not_after.strftime(fmt)}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id>{domain}</id>
        </domains>
        <publish>
          <topics>
{topics(publish + ROS_BASICS + NODE_SERVICES)}
          </topics>
        </publish>
        <subscribe>
          <topics>
{topics(subscribe + ROS_BASICS + NODE_SERVICES)}
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"""


def write_keystore(root: str | os.PathLike, team: list[str], domain: int = 0) -> dict[str, Path]:
    """Write the keystore for ``team`` under ``root``; returns enclave name -> its directory."""
    _x509, _hashes, serialization, ec, _pk, _oid = _crypto()
    root = Path(root)
    if (root / "enclaves").exists() and any((root / "enclaves").iterdir()):
        raise LiveBtError(f"{root}: already holds a keystore (enclaves/); choose an empty directory")
    pem = serialization.Encoding.PEM
    ca_key = ec.generate_private_key(ec.SECP256R1())
    ca = _cert("live_bt keystore CA", ca_key, None, None, ca=True)
    _write(root / "private" / "ca.key.pem", ca_key.private_bytes(pem, serialization.PrivateFormat.PKCS8,
                                                                  serialization.NoEncryption()), private=True)
    _write(root / "public" / "ca.cert.pem", ca.public_bytes(pem))
    for role in ("identity_ca", "permissions_ca"):
        _link(root / "private" / f"{role}.key.pem", "ca.key.pem")
        _link(root / "public" / f"{role}.cert.pem", "ca.cert.pem")
    gov = governance_xml(domain).encode()
    _write(root / "enclaves" / "governance.xml", gov)
    _write(root / "enclaves" / "governance.p7s", _smime(gov, ca, ca_key))
    now = datetime.datetime.now(datetime.UTC)
    until = now + datetime.timedelta(days=VALID_DAYS)
    out = {}
    for enclave, (pub, sub) in enclave_topics(team).items():
        d = root / "enclaves" / enclave.strip("/")
        key = ec.generate_private_key(ec.SECP256R1())
        cert = _cert(enclave, key, ca.subject, ca_key, ca=False)
        _write(d / "key.pem", key.private_bytes(pem, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()),
               private=True)
        _write(d / "cert.pem", cert.public_bytes(pem))
        perms = permissions_xml(enclave, pub, sub, domain, now, until).encode()
        _write(d / "permissions.xml", perms)
        _write(d / "permissions.p7s", _smime(perms, ca, ca_key))
        up = os.path.relpath(root, d)
        _link(d / "governance.p7s", os.path.join(up, "enclaves", "governance.p7s"))
        _link(d / "identity_ca.cert.pem", os.path.join(up, "public", "identity_ca.cert.pem"))
        _link(d / "permissions_ca.cert.pem", os.path.join(up, "public", "permissions_ca.cert.pem"))
        out[enclave] = d
    return out
