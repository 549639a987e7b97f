"""The verify stage: an independent certificate of an exported trajectory against its task."""

from .certificate import CHECKS, Certificate, CertificateUnsupported, CheckResult, Failure, certify

__all__ = ["CHECKS", "Certificate", "CertificateUnsupported", "CheckResult", "Failure", "certify"]
