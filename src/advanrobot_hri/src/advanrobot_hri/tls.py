"""TLS for the interface: a self-signed certificate made at first start when ~tls_self_signed is set (no rospy).

A shop has no certificate authority for its robot; a self-signed certificate still encrypts the Wi-Fi traffic
(passwords, session cookies) against passive listeners, and a browser that has accepted it once warns if it ever
changes. `cryptography` (Debian/Ubuntu python3-cryptography, rosdep key python3-cryptography) is imported only
here, only when a certificate is generated, with APIs that Ubuntu 20.04's version (2.8) also has."""
import datetime
import ipaddress
import os
import socket


class TlsError(RuntimeError):
    """The certificate cannot be read or made; the message says which file and why."""


def ensure_certificate(cert_file, key_file, generate, names=(), days=3650):
    """Checks cert_file/key_file exist; when they do not and `generate` is set, writes a self-signed pair (key
    mode 0600, atomically) for `names` (host names and IP addresses, plus localhost and this host's name).
    Returns True when it generated one."""
    if os.path.isfile(cert_file) and os.path.isfile(key_file):
        return False
    if not generate:
        raise TlsError(f"~tls_cert_file {cert_file} or ~tls_key_file {key_file} does not exist; give a PEM "
                       "certificate and key, or set ~tls_self_signed to generate them")
    try:
        from cryptography import x509
        from cryptography.hazmat.backends import default_backend
        from cryptography.hazmat.primitives import hashes, serialization
        from cryptography.hazmat.primitives.asymmetric import ec
        from cryptography.x509.oid import NameOID
    except ImportError as exc:
        raise TlsError(f"~tls_self_signed needs the Python package cryptography (apt install python3-cryptography): "
                       f"{exc}") from None
    hostname = socket.gethostname()
    dns, ips = [], []
    for name in ["localhost", "127.0.0.1", "::1", hostname, *names]:
        if not name or name in ("0.0.0.0", "::"):
            continue
        try:
            ip = ipaddress.ip_address(name)
            if ip not in ips:
                ips.append(ip)
        except ValueError:
            if name not in dns:
                dns.append(name)
    key = ec.generate_private_key(ec.SECP256R1(), default_backend())
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, f"advanrobot {hostname}"[:64])])
    now = datetime.datetime.now(datetime.timezone.utc)
    cert = (x509.CertificateBuilder()
            .subject_name(subject).issuer_name(subject).public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - datetime.timedelta(days=1)).not_valid_after(now + datetime.timedelta(days=days))
            .add_extension(x509.SubjectAlternativeName([x509.DNSName(d) for d in dns]
                                                       + [x509.IPAddress(i) for i in ips]), critical=False)
            .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
            .sign(key, hashes.SHA256(), default_backend()))
    key_pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.TraditionalOpenSSL,
                                serialization.NoEncryption())
    _write(key_file, key_pem, 0o600)
    _write(cert_file, cert.public_bytes(serialization.Encoding.PEM), 0o644)
    return True


def _write(path, data, mode):
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
        tmp = f"{path}.tmp{os.getpid()}"
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)  # novermin (bit flags, not a union type)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except OSError as exc:
        raise TlsError(f"cannot write {path}: {exc}") from None
