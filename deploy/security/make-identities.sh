#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# A test PKI for winnow over DDS Security (README "Security"): one CA, an identity per server and
# client, the governance and permissions documents signed by the CA, and for each identity a
# Cyclone DDS fragment that enables the three OMG plugins with them, plus (servers) a winnowd
# configuration and (clients) an environment file.
#
#   make-identities.sh -o OUT [--server NAME]… [--client NAME]… [--domains MIN-MAX]
#                      [--protection ENCRYPT|SIGN|NONE] [--days N]
#
# Idempotent: the CA and every identity already in OUT are kept (their keys are never made
# again); the governance and permissions are written and signed again each run, and the
# permissions grant every identity found in OUT (OUT/servers/*, OUT/clients/*), so a second run
# that adds one client keeps the others working. About 1 s for a CA, 2 servers and 2 clients.
#
# Permissions (enforced by the DDS Security access-control plugin, not by winnow):
#   servers  publish JobStatus, SeparationSample, JobResult, ServerInfo, JobClaim (default
#            partition); subscribe to every topic in every partition.
#   clients  publish JobRequest, JobCancel, CropParameterSet only in the partition
#            `owner.<NAME>` (winnowd reads the writer's partition as the owner: README "Security");
#            subscribe to JobStatus, SeparationSample, JobResult, ServerInfo, JobClaim.
# A test CA signs identities and documents alike, its key unencrypted beside them: for a real
# deployment keep the CA key offline and use separate identity and permissions CAs.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' >&2; exit 2; }
out="" servers=() clients=() domains="0-230" protection="ENCRYPT" days=3650
while (($#)); do
  case $1 in
    -o|--out) out=${2:?}; shift 2 ;;
    --server) servers+=("${2:?}"); shift 2 ;;
    --client) clients+=("${2:?}"); shift 2 ;;
    --domains) domains=${2:?}; shift 2 ;;
    --protection) protection=${2:?}; shift 2 ;;
    --days) days=${2:?}; shift 2 ;;
    -h|--help) usage ;;
    *) echo "make-identities.sh: unknown argument '$1' (expected -o OUT, --server NAME, --client NAME, --domains MIN-MAX, --protection ENCRYPT|SIGN|NONE, --days N)" >&2; exit 2 ;;
  esac
done
[[ -n $out ]] || { echo "make-identities.sh: -o OUT is required (the folder for the CA, identities and documents; not inside the repository)" >&2; exit 2; }
case $protection in ENCRYPT|SIGN|NONE) ;; *) echo "make-identities.sh: --protection '$protection': expected ENCRYPT, SIGN or NONE" >&2; exit 2 ;; esac
[[ $domains =~ ^([0-9]+)-([0-9]+)$ ]] || { echo "make-identities.sh: --domains '$domains': expected MIN-MAX, e.g. 0-232" >&2; exit 2; }
dmin=${BASH_REMATCH[1]} dmax=${BASH_REMATCH[2]}
# Cyclone's access-control parser refuses a domain id above 230 in these documents (the DDS
# Security specification's range), though winnow's domains go to 232.
((dmin <= dmax && dmax <= 230)) || { echo "make-identities.sh: --domains '$domains': expected MIN ≤ MAX ≤ 230 (DDS Security's domain ids)" >&2; exit 2; }
for name in "${servers[@]}" "${clients[@]}"; do
  # The name becomes a subject CN, a partition name and a file name: no spaces (Cyclone compares
  # subject names split at commas and spaces), no wildcard characters (a partition `owner.*`
  # would be a pattern), no '/'.
  [[ $name =~ ^[A-Za-z0-9_.-]+$ ]] || { echo "make-identities.sh: name '$name': expected letters, digits, '_', '.', '-' only" >&2; exit 2; }
done

# The plugins: Debian ships them in the library's own folder (libddsc0debian), outside the
# loader's search path, so they are named by absolute path.
plugin_dir=${WINNOW_DDS_SECURITY_DIR:-}
if [[ -z $plugin_dir ]]; then
  for d in /usr/lib/x86_64-linux-gnu/libddsc0debian /usr/lib/"$(uname -m)"-linux-gnu/libddsc0debian \
           /usr/lib/x86_64-linux-gnu /usr/lib /usr/local/lib; do
    [[ -f $d/libdds_security_auth.so ]] && { plugin_dir=$d; break; }
  done
fi
[[ -n $plugin_dir && -f $plugin_dir/libdds_security_auth.so ]] ||
  { echo "make-identities.sh: libdds_security_auth.so not found (looked in the libddsc0debian folder and /usr/lib); set WINNOW_DDS_SECURITY_DIR to its folder" >&2; exit 4; }

mkdir -p "$out/servers" "$out/clients"
out=$(cd "$out" && pwd)
umask 077
subject() { echo "/C=NL/O=winnow/CN=$1"; }
dn() { echo "C=NL,O=winnow,CN=$1"; }     # as Cyclone compares it with the certificate's subject
ssl() { openssl "$@" 2>"$out/openssl.err" || { cat "$out/openssl.err" >&2; exit 4; }; }

if [[ ! -f $out/ca.pem ]]; then
  ssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout "$out/ca.key" \
    -out "$out/ca.pem" -days "$days" -subj "/C=NL/O=winnow/CN=winnow-test-ca"
fi

identity() {  # identity ROLE NAME: key and certificate signed by the CA, kept when present
  local dir=$out/$1/$2
  mkdir -p "$dir"
  [[ -f $dir/cert.pem ]] && return 0
  ssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -keyout "$dir/key.pem" \
    -out "$dir/req.csr" -subj "$(subject "$2")"
  ssl x509 -req -in "$dir/req.csr" -CA "$out/ca.pem" -CAkey "$out/ca.key" -CAcreateserial \
    -out "$dir/cert.pem" -days "$days"
  rm -f "$dir/req.csr"
}
for name in "${servers[@]}"; do identity servers "$name"; done
for name in "${clients[@]}"; do identity clients "$name"; done

topics() { local t; echo "<topics>"; for t in "$@"; do echo "  <topic>winnow_$t</topic>"; done; echo "</topics>"; }
domain_ids="<domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
xsd='xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"'

cat >"$out/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds $xsd xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
<domain_access_rules><domain_rule>
  $domain_ids
  <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
  <enable_join_access_control>true</enable_join_access_control>
  <discovery_protection_kind>$protection</discovery_protection_kind>
  <liveliness_protection_kind>$protection</liveliness_protection_kind>
  <rtps_protection_kind>$protection</rtps_protection_kind>
  <topic_access_rules><topic_rule>
    <topic_expression>*</topic_expression>
    <enable_discovery_protection>true</enable_discovery_protection>
    <enable_liveliness_protection>true</enable_liveliness_protection>
    <enable_read_access_control>true</enable_read_access_control>
    <enable_write_access_control>true</enable_write_access_control>
    <metadata_protection_kind>$protection</metadata_protection_kind>
    <data_protection_kind>$protection</data_protection_kind>
  </topic_rule></topic_access_rules>
</domain_rule></domain_access_rules>
</dds>
EOF

server_topics=(JobStatus SeparationSample JobResult ServerInfo JobClaim)
client_topics=(JobRequest JobCancel CropParameterSet)
validity="<validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-12-31T23:59:59</not_after></validity>"
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo "<dds $xsd xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">"
  echo "<permissions>"
  for dir in "$out"/servers/*/; do
    [[ -f $dir/cert.pem ]] || continue
    name=$(basename "$dir")
    # Two subscribe rules: a rule without <partitions> covers only the default partition
    # (ServerInfo, JobClaim), the wildcard one the clients' owner.<name> partitions.
    cat <<EOF
<grant name="server_$name"><subject_name>$(dn "$name")</subject_name>$validity
  <allow_rule>$domain_ids
    <publish>$(topics "${server_topics[@]}")</publish>
    <subscribe><topics><topic>*</topic></topics></subscribe>
    <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
  </allow_rule>
  <default>DENY</default>
</grant>
EOF
  done
  for dir in "$out"/clients/*/; do
    [[ -f $dir/cert.pem ]] || continue
    name=$(basename "$dir")
    cat <<EOF
<grant name="client_$name"><subject_name>$(dn "$name")</subject_name>$validity
  <allow_rule>$domain_ids
    <publish>$(topics "${client_topics[@]}")<partitions><partition>owner.$name</partition></partitions></publish>
    <subscribe>$(topics "${server_topics[@]}")</subscribe>
  </allow_rule>
  <default>DENY</default>
</grant>
EOF
  done
  echo "</permissions></dds>"
} >"$out/permissions.xml"

for doc in governance permissions; do
  ssl smime -sign -in "$out/$doc.xml" -text -out "$out/$doc.p7s" -signer "$out/ca.pem" -inkey "$out/ca.key"
done
rm -f "$out/openssl.err"

# Per identity: the Security fragment of the Cyclone configuration (appended to a network
# configuration in CYCLONEDDS_URI or winnowd's dds_config, comma-separated).
fragment() {  # fragment DIR
  local dir=$1
  cat >"$dir/security.xml" <<EOF
<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any"><Security>
  <Authentication>
    <Library path="$plugin_dir/libdds_security_auth.so" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
    <IdentityCA>file:$out/ca.pem</IdentityCA>
    <IdentityCertificate>file:$dir/cert.pem</IdentityCertificate>
    <PrivateKey>file:$dir/key.pem</PrivateKey>
  </Authentication>
  <AccessControl>
    <Library path="$plugin_dir/libdds_security_ac.so" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
    <PermissionsCA>file:$out/ca.pem</PermissionsCA>
    <Governance>file:$out/governance.p7s</Governance>
    <Permissions>file:$out/permissions.p7s</Permissions>
  </AccessControl>
  <Cryptographic>
    <Library path="$plugin_dir/libdds_security_crypto.so" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
  </Cryptographic>
</Security></Domain></CycloneDDS>
EOF
}
network=${WINNOW_DDS_NETWORK_CONFIG:-/etc/winnow/cyclonedds-loopback.xml}
for dir in "$out"/servers/*/; do
  [[ -f $dir/cert.pem ]] || continue
  dir=${dir%/}
  fragment "$dir"
  # winnowd --config FILE: the network configuration plus this identity, and owners from identities.
  printf '{\n  "dds_config": "file://%s,file://%s/security.xml",\n  "owner_from_identity": true,\n  "server_id": "%s"\n}\n' \
    "$network" "$dir" "$(basename "$dir")" >"$dir/winnowd.json"
done
for dir in "$out"/clients/*/; do
  [[ -f $dir/cert.pem ]] || continue
  dir=${dir%/}
  fragment "$dir"
  # `source` it before running winnow: the client writes in its own owner.<name> partition.
  printf 'export CYCLONEDDS_URI=file://%s,file://%s/security.xml\nexport WINNOW_IDENTITY=%s\n' \
    "$network" "$dir" "$(basename "$dir")" >"$dir/env"
done
# Keys private to the user who ran this (umask 077 above); everything else readable, so another
# user (winnowd's) needs only its own key: chown it.
chmod 755 "$out" "$out/servers" "$out/clients" "$out"/servers/*/ "$out"/clients/*/ 2>/dev/null || true
find "$out" -type f ! -name '*.key' ! -name 'key.pem' -exec chmod 644 {} +
echo "$out"
