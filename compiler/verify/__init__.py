"""The verify stage: an independent certificate of an exported trajectory against its task."""

from .certificate import Certificate, CertificateUnsupported, certify

__all__ = ["Certificate", "CertificateUnsupported", "certify"]
