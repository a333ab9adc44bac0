#!/usr/bin/env bash
# Makes everything DDS-Security needs for SceneBot's services (docs/SECURITY.md), with openssl:
#   - an identity CA and a permissions CA (ECDSA P-256, as the builtin PKI-DH plugin expects);
#   - one identity per service (key and certificate signed by the identity CA);
#   - the governance document: on the given domains, rt/scenebot/* is discovered, read and written
#     only by authenticated participants whose permissions allow it, and its data and metadata are
#     encrypted; Unitree's own topics (rt/lowstate, rt/lowcmd, rt/secondary_imu) stay open, because
#     the robot's firmware speaks them without DDS-Security;
#   - one permissions document per identity (each service may publish what it publishes and
#     subscribe to what it reads, nothing more); both documents signed by the permissions CA.
#
#   scripts/security/make_ca.sh OUT_DIR [--domain N]... [--identity NAME:PUB,..:SUB,..]...
#                               [--rtps-protection NONE|SIGN|ENCRYPT] [--closed] [--days N] [--force]
#
#   OUT_DIR              where the files go; never inside this repository (keys are secrets)
#   --domain N           a domain the rules and permissions cover (repeatable; default 0)
#   --identity SPEC      one more identity: NAME, then the rt/scenebot/ topics it publishes and those it
#                        subscribes to, comma-separated (either list may be empty), e.g. eval::ground_truth
#   --rtps-protection K  protection of whole RTPS messages (default NONE; SIGN or ENCRYPT need --closed)
#   --closed             refuse unauthenticated participants altogether (also closes Unitree's topics:
#                        only for setups where every participant, sim included, is secured)
#   --days N             validity of certificates and permissions (default 365)
#   --force              overwrite an OUT_DIR that already holds a CA
#
# Output (SCENEBOT_SECURITY_DIR=OUT_DIR, SCENEBOT_SECURITY_IDENTITY=NAME selects one identity):
#   OUT_DIR/identity_ca.pem  permissions_ca.pem  governance.xml  governance.p7s  guid_prefixes.txt
#   OUT_DIR/NAME/cert.pem  key.pem  permissions.xml  permissions.p7s
#   OUT_DIR/ca/identity_ca.key  permissions_ca.key   (the CAs' keys: keep them off the robot and laptop)
#
# rtps_protection stays NONE by default because it applies to every message of a secured
# participant, the Unitree topics' too, and an unauthenticated participant (the robot's firmware)
# cannot read those; rt/scenebot/* is encrypted per topic instead (data and metadata).
set -euo pipefail

die() { echo "make_ca.sh: $*" >&2; exit 2; }

# The services and their rt/scenebot/ topics: NAME:PUBLISHES:SUBSCRIBES (what each main() creates).
identities=(
  "sim:lidar,ground_truth,health:"
  "robot:joint_state,imu,health:joint_targets,estop,arm"
  "odometry:odometry,health:lidar"
  "fusion:root_state,health:odometry"
  "reference:reference,health:contact_command"
  "policy:joint_targets,health:root_state,reference,joint_state"
  "teleop:contact_command,arm,estop:health"
  "launch::health"
)

out="" domains=() rtps=NONE allow_unauthenticated=true days=365 force=0
while [ $# -gt 0 ]; do
  case "$1" in
    --domain) [ $# -ge 2 ] || die "--domain needs a value"; domains+=("$2"); shift 2 ;;
    --identity) [ $# -ge 2 ] || die "--identity needs a value"; identities+=("$2"); shift 2 ;;
    --rtps-protection) [ $# -ge 2 ] || die "--rtps-protection needs a value"; rtps="$2"; shift 2 ;;
    --closed) allow_unauthenticated=false; shift ;;
    --days) [ $# -ge 2 ] || die "--days needs a value"; days="$2"; shift 2 ;;
    --force) force=1; shift ;;
    -h|--help) sed -n '2,33p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) [ -z "$out" ] || die "one OUT_DIR only ('$out', then '$1')"; out="$1"; shift ;;
  esac
done
[ -n "$out" ] || die "usage: make_ca.sh OUT_DIR [options] (see --help)"
[ ${#domains[@]} -gt 0 ] || domains=(0)
for d in "${domains[@]}"; do
  [[ "$d" =~ ^[0-9]+$ ]] && [ "$d" -le 232 ] || die "--domain '$d' is not a domain id in 0..232"
done
case "$rtps" in NONE|SIGN|ENCRYPT) ;; *) die "--rtps-protection '$rtps': expected NONE, SIGN or ENCRYPT" ;; esac
if [ "$rtps" != NONE ] && [ "$allow_unauthenticated" = true ]; then
  die "--rtps-protection $rtps needs --closed: an unauthenticated participant cannot take part in protected RTPS messages"
fi
[[ "$days" =~ ^[0-9]+$ ]] && [ "$days" -ge 1 ] || die "--days '$days' is not a positive integer"
command -v openssl >/dev/null || die "openssl not found (Debian: apt-get install openssl)"

# Never into the repository: the identities' keys are secrets.
repo=$(cd "$(dirname "$0")/../.." && pwd -P)
out=$(realpath -m "$out")
case "$out/" in "$repo"/*) die "OUT_DIR $out is inside the repository $repo: keys do not belong in git" ;; esac
mkdir -p "$out"
if [ -e "$out/identity_ca.pem" ] && [ "$force" != 1 ]; then
  die "$out already holds a CA (identity_ca.pem); pass --force to replace it and every identity"
fi

names=()
for spec in "${identities[@]}"; do
  IFS=: read -r name pubs subs extra <<< "$spec"
  [ -z "${extra:-}" ] && [[ "$spec" == *:*:* ]] || die "--identity '$spec': expected NAME:PUB,..:SUB,.."
  [[ "$name" =~ ^[A-Za-z0-9_-]+$ ]] || die "--identity '$spec': NAME may use letters, digits, '_' and '-'"
  for t in ${pubs//,/ } ${subs//,/ }; do
    [[ "$t" =~ ^[A-Za-z0-9_/]+$ ]] || die "--identity '$spec': topic '$t' may use letters, digits, '_' and '/'"
  done
  for n in "${names[@]}"; do [ "$n" != "$name" ] || die "identity '$name' given twice"; done
  names+=("$name")
done

umask 077
mkdir -p "$out/ca"
now=$(date -u +%Y-%m-%dT%H:%M:%S)
since=$(date -u -d "-1 hour" +%Y-%m-%dT%H:%M:%S)  # a laptop's clock a little behind the robot's
until=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
quiet() { "$@" > /dev/null 2>"$out/ca/openssl.err" || { cat "$out/ca/openssl.err" >&2; die "failed: $*"; }; }

new_key() { quiet openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1"; }
new_ca() {  # KEY CERT SUBJECT
  new_key "$1"
  quiet openssl req -x509 -new -key "$1" -out "$2" -days "$days" -sha256 -subj "$3" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
}
sign_doc() { quiet openssl smime -sign -in "$1" -text -out "$2" -signer "$out/permissions_ca.pem" -inkey "$out/ca/permissions_ca.key"; }

new_ca "$out/ca/identity_ca.key" "$out/identity_ca.pem" "/O=SceneBot/CN=SceneBot Identity CA"
new_ca "$out/ca/permissions_ca.key" "$out/permissions_ca.pem" "/O=SceneBot/CN=SceneBot Permissions CA"

domain_ids() { for d in "${domains[@]}"; do printf '<id>%s</id>' "$d"; done; }
topic_rule() {  # EXPRESSION PROTECTED(true|false)
  local on=$2 kind=NONE
  [ "$on" = true ] && kind=ENCRYPT
  cat <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>$on</enable_discovery_protection>
          <enable_liveliness_protection>$on</enable_liveliness_protection>
          <enable_read_access_control>$on</enable_read_access_control>
          <enable_write_access_control>$on</enable_write_access_control>
          <metadata_protection_kind>$kind</metadata_protection_kind>
          <data_protection_kind>$kind</data_protection_kind>
        </topic_rule>
EOF
}

{
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- SceneBot governance (scripts/security/make_ca.sh, $now UTC). docs/SECURITY.md. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$(domain_ids)</domains>
      <allow_unauthenticated_participants>$allow_unauthenticated</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>$rtps</rtps_protection_kind>
      <topic_access_rules>
EOF
  topic_rule "rt/scenebot/*" true
  # Unitree's wire: the robot's firmware has no DDS-Security (CRC-sealed, not authenticated).
  for t in rt/lowstate rt/lowcmd rt/secondary_imu; do topic_rule "$t" false; done
  cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
} > "$out/governance.xml"
sign_doc "$out/governance.xml" "$out/governance.p7s"

topics_xml() {  # KIND(publish|subscribe) LIST
  [ -n "$2" ] || return 0
  printf '        <%s>\n          <topics>\n' "$1"
  for t in ${2//,/ }; do printf '            <topic>rt/scenebot/%s</topic>\n' "$t"; done
  printf '          </topics>\n        </%s>\n' "$1"
}

for spec in "${identities[@]}"; do
  IFS=: read -r name pubs subs <<< "$spec"
  dir="$out/$name"
  mkdir -p "$dir"
  new_key "$dir/key.pem"
  quiet openssl req -new -key "$dir/key.pem" -out "$dir/cert.csr" -subj "/CN=$name"
  printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' > "$dir/cert.ext"
  quiet openssl x509 -req -in "$dir/cert.csr" -out "$dir/cert.pem" -days "$days" -sha256 -extfile "$dir/cert.ext" \
    -CA "$out/identity_ca.pem" -CAkey "$out/ca/identity_ca.key" -set_serial "0x$(openssl rand -hex 8)"
  rm -f "$dir/cert.csr" "$dir/cert.ext"
  {
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- SceneBot permissions of '$name' (scripts/security/make_ca.sh). docs/SECURITY.md. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name</subject_name>
      <validity>
        <not_before>$since</not_before>
        <not_after>$until</not_after>
      </validity>
      <allow_rule>
        <domains>$(domain_ids)</domains>
EOF
    topics_xml publish "$pubs"
    topics_xml subscribe "$subs"
    cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  } > "$dir/permissions.xml"
  sign_doc "$dir/permissions.xml" "$dir/permissions.p7s"
done
# Each identity's GUID prefix under PKI-DH: 1 bit set, then the first 47 bits of SHA-256 over the
# DER subject name (DDS-Security 9.3.3). The smaller GUID begins the handshake, and a Cyclone DDS
# 0.10 participant cannot answer a Fast DDS 2.9 one's request: a Fast <-> Cyclone pair works only
# where the Cyclone side's prefix is the smaller (docs/SECURITY.md).
guid_prefix() {  # CERT
  local line off hl l h
  line=$(openssl asn1parse -in "$1" | awk '/d=3 .*(UTCTIME|GENERALIZEDTIME)/{t=1; next} t && /d=2/{print; exit}')
  off=${line%%:*}
  hl=$(sed -E 's/.*hl= *([0-9]+).*/\1/' <<< "$line")
  l=$(sed -E 's/.* l= *([0-9]+).*/\1/' <<< "$line")
  h=$(openssl x509 -in "$1" -outform DER | tail -c +$((off + 1)) | head -c $((hl + l)) | openssl dgst -sha256 -r | cut -c1-12)
  printf '%012x' $(( (1 << 47) | (0x$h >> 1) ))
}
{
  echo "# identity  PKI-DH GUID prefix (first 6 bytes); Fast <-> Cyclone pairs need the Cyclone one smaller"
  for n in "${names[@]}"; do printf '%-10s  %s\n' "$n" "$(guid_prefix "$out/$n/cert.pem")"; done
} > "$out/guid_prefixes.txt"
rm -f "$out/ca/openssl.err"
# Public parts readable; keys stay owner-only.
chmod 755 "$out" && chmod 644 "$out"/*.pem "$out"/*.xml "$out"/*.p7s "$out"/guid_prefixes.txt
for n in "${names[@]}"; do chmod 755 "$out/$n" && chmod 644 "$out/$n"/cert.pem "$out/$n"/permissions.*; done

echo "make_ca.sh: $out: CAs, governance (domains ${domains[*]}, rtps_protection $rtps," \
     "unauthenticated participants $([ "$allow_unauthenticated" = true ] && echo allowed || echo refused))," \
     "identities: ${names[*]}"
