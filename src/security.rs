//! `a2v security`: SROS2 keystores, in the layout `ros2 security create_keystore` and
//! `create_enclave` make, so that rmw_fastrtps, rmw_cyclonedds and our nodes read the same
//! files: one ECDSA P-256 CA for identities and permissions, the domain's governance and each
//! enclave's permissions signed by it as S/MIME, each enclave's key and certificate.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use openssl::asn1::Asn1Time;
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::BasicConstraints;
use openssl::x509::{X509Name, X509};

#[derive(clap::Subcommand)]
pub enum SecurityCommand {
    /// A keystore: its CA (public/, private/) and the domain's governance (enclaves/).
    CreateKeystore {
        /// The keystore's folder (ROS_SECURITY_KEYSTORE); it must not be a keystore yet.
        keystore: PathBuf,
    },
    /// An enclave of a keystore: its key, certificate and permissions, to publish and
    /// subscribe every topic; a node takes it with `--ros-args --enclave NAME`.
    CreateEnclave {
        /// The keystore's folder, made by create-keystore (or `ros2 security`).
        keystore: PathBuf,
        /// The enclave's absolute name, such as /a2v/avatar.
        enclave: String,
    },
}

pub fn run(command: SecurityCommand) -> Result<()> {
    match command {
        SecurityCommand::CreateKeystore { keystore } => create_keystore(&keystore),
        SecurityCommand::CreateEnclave { keystore, enclave } => create_enclave(&keystore, &enclave),
    }
}

/// The certificates and documents last as long as SROS2's (ten years).
const DAYS: u32 = 3650;
/// The domains the governance and permissions cover: every one ROS 2 allows.
const DOMAINS: &str = "<domains><id_range><min>0</min><max>232</max></id_range></domains>";

fn create_keystore(keystore: &Path) -> Result<()> {
    if keystore.join("public/ca.cert.pem").exists() {
        bail!("{} is a keystore already", keystore.display());
    }
    for dir in ["public", "private", "enclaves"] {
        std::fs::create_dir_all(keystore.join(dir))
            .with_context(|| format!("cannot create {}", keystore.join(dir).display()))?;
    }
    let key = ec_key()?;
    let ca = certificate("sros2CA", &key, None, true)?;
    write(
        &keystore.join("private/ca.key.pem"),
        &key.private_key_to_pem_pkcs8()?,
    )?;
    write(&keystore.join("public/ca.cert.pem"), &ca.to_pem()?)?;
    for role in ["identity_ca", "permissions_ca"] {
        link(
            "ca.cert.pem",
            &keystore.join(format!("public/{role}.cert.pem")),
        )?;
        link(
            "ca.key.pem",
            &keystore.join(format!("private/{role}.key.pem")),
        )?;
    }
    let governance = governance();
    write(
        &keystore.join("enclaves/governance.xml"),
        governance.as_bytes(),
    )?;
    let signed = sign(governance.as_bytes(), &ca, &key)?;
    write(&keystore.join("enclaves/governance.p7s"), &signed)?;
    println!("created keystore {}", keystore.display());
    Ok(())
}

fn create_enclave(keystore: &Path, enclave: &str) -> Result<()> {
    if !enclave.starts_with('/') || enclave.contains("//") || enclave.ends_with('/') {
        bail!("enclave {enclave:?}: expected an absolute name such as /a2v/avatar");
    }
    let read = |path: &str| {
        let path = keystore.join(path);
        std::fs::read(&path).with_context(|| {
            format!(
                "cannot read {} (`a2v security create-keystore {}` makes it)",
                path.display(),
                keystore.display()
            )
        })
    };
    let ca = X509::from_pem(&read("public/permissions_ca.cert.pem")?)?;
    let ca_key = PKey::private_key_from_pem(&read("private/permissions_ca.key.pem")?)?;
    let dir = keystore.join("enclaves").join(&enclave[1..]);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let key = ec_key()?;
    let cert = certificate(enclave, &key, Some((&ca, &ca_key)), false)?;
    write(&dir.join("key.pem"), &key.private_key_to_pem_pkcs8()?)?;
    write(&dir.join("cert.pem"), &cert.to_pem()?)?;
    let permissions = permissions(enclave, &cert)?;
    write(&dir.join("permissions.xml"), permissions.as_bytes())?;
    write(
        &dir.join("permissions.p7s"),
        &sign(permissions.as_bytes(), &ca, &ca_key)?,
    )?;
    // As SROS2: links into the keystore, relative, so that it can be moved whole.
    let up = "../".repeat(enclave.matches('/').count());
    link(&format!("{up}governance.p7s"), &dir.join("governance.p7s"))?;
    for role in ["identity_ca", "permissions_ca"] {
        let target = format!("{up}../public/{role}.cert.pem");
        link(&target, &dir.join(format!("{role}.cert.pem")))?;
    }
    println!("created enclave {enclave} in {}", dir.display());
    Ok(())
}

fn ec_key() -> Result<PKey<Private>> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1)?;
    Ok(PKey::from_ec_key(EcKey::generate(&group)?)?)
}

/// An X.509 certificate for `common_name`, signed by `issuer` (self-signed without one).
fn certificate(
    common_name: &str,
    key: &PKey<Private>,
    issuer: Option<(&X509, &PKey<Private>)>,
    ca: bool,
) -> Result<X509> {
    let mut name = X509Name::builder()?;
    name.append_entry_by_nid(Nid::COMMONNAME, common_name)?;
    let name = name.build();
    let mut serial = BigNum::new()?;
    serial.rand(127, MsbOption::MAYBE_ZERO, false)?;
    let mut b = X509::builder()?;
    b.set_version(2)?;
    let serial = serial.to_asn1_integer()?;
    b.set_serial_number(&serial)?;
    b.set_subject_name(&name)?;
    b.set_issuer_name(issuer.map_or(&name, |(cert, _)| cert.subject_name()))?;
    b.set_pubkey(key)?;
    let (not_before, not_after) = (Asn1Time::days_from_now(0)?, Asn1Time::days_from_now(DAYS)?);
    b.set_not_before(&not_before)?;
    b.set_not_after(&not_after)?;
    let mut constraints = BasicConstraints::new();
    constraints.critical();
    if ca {
        constraints.ca();
    }
    b.append_extension(constraints.build()?)?;
    b.sign(issuer.map_or(key, |(_, k)| k), MessageDigest::sha256())?;
    Ok(b.build())
}

/// `document` signed by `cert`'s key, as S/MIME with the text detached (as SROS2 signs).
fn sign(document: &[u8], cert: &X509, key: &PKey<Private>) -> Result<Vec<u8>> {
    let flags = Pkcs7Flags::DETACHED | Pkcs7Flags::TEXT;
    let no_more_certs: Stack<X509> = Stack::new()?;
    let signed = Pkcs7::sign(cert, key, &no_more_certs, document, flags)?;
    Ok(signed.to_smime(document, flags)?)
}

/// SROS2's default governance: only authenticated participants join, discovery and liveliness
/// encrypted, messages signed, every topic's data and metadata encrypted and access-controlled.
fn governance() -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      {DOMAINS}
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
"#
    )
}

/// An enclave's grant: publish and subscribe every topic, for as long as its certificate.
fn permissions(enclave: &str, cert: &X509) -> Result<String> {
    let time = |t: &openssl::asn1::Asn1TimeRef| -> Result<String> {
        // ASN.1 prints "Dec 22 13:00:00 2026 GMT"; the document wants ISO 8601.
        let epoch = Asn1Time::from_unix(0)?;
        let diff = epoch.diff(t)?;
        let secs = i64::from(diff.days) * 86_400 + i64::from(diff.secs);
        Ok(iso8601(secs))
    };
    let (not_before, not_after) = (time(cert.not_before())?, time(cert.not_after())?);
    let topics = "<topics><topic>*</topic></topics>";
    Ok(format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{enclave}">
      <subject_name>CN={enclave}</subject_name>
      <validity>
        <not_before>{not_before}</not_before>
        <not_after>{not_after}</not_after>
      </validity>
      <allow_rule>
        {DOMAINS}
        <publish>{topics}</publish>
        <subscribe>{topics}</subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#
    ))
}

/// Seconds since the epoch as `YYYY-MM-DDTHH:MM:SS` (UTC).
fn iso8601(secs: i64) -> String {
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's days-to-civil.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let (h, m, s) = (rem / 3600, rem % 3600 / 60, rem % 60);
    format!("{year:04}-{month:02}-{day:02}T{h:02}:{m:02}:{s:02}")
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

fn link(target: &str, path: &Path) -> Result<()> {
    let _ = std::fs::remove_file(path);
    std::os::unix::fs::symlink(target, path)
        .with_context(|| format!("cannot link {} to {target}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso8601_matches_known_dates() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00");
        assert_eq!(iso8601(951_782_400), "2000-02-29T00:00:00");
        assert_eq!(iso8601(1_797_946_336), "2026-12-22T13:32:16");
    }
}
