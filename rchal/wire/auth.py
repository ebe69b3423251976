"""The token handshake both ends compute: an HMAC-SHA256 challenge in each direction.

The host and the device server share a secret token; neither sends it. The host sends a
fresh nonce (AUTH step 1), the device answers with its own; the host proves the token with
``host_proof`` (AUTH step 2) and the device answers with ``device_proof``, so each end knows
the other holds the token and a recorded exchange replays on neither (both nonces are new
per connection). docs/link-protocol.md, section 8, has the frames.
"""
from __future__ import annotations

import hashlib
import hmac
import secrets

NONCE_SIZE = 16
"""Bytes of each end's nonce."""
PROOF_SIZE = hashlib.sha256().digest_size
"""Bytes of a proof (HMAC-SHA256)."""
STEP_CHALLENGE, STEP_PROOF = 1, 2
"""AUTH requests' ``arg``: the host's nonce, then its proof."""


def new_nonce() -> bytes:
    return secrets.token_bytes(NONCE_SIZE)


def new_token() -> str:
    """A token for a server started without one: 32 URL-safe characters (192 bits)."""
    return secrets.token_urlsafe(24)


def host_proof(token: str, host_nonce: bytes, device_nonce: bytes) -> bytes:
    return hmac.new(token.encode(), b"rcsdk-link host" + device_nonce + host_nonce, hashlib.sha256).digest()


def device_proof(token: str, host_nonce: bytes, device_nonce: bytes) -> bytes:
    return hmac.new(token.encode(), b"rcsdk-link device" + host_nonce + device_nonce, hashlib.sha256).digest()


def proof_holds(expected: bytes, received: bytes) -> bool:
    """Constant-time comparison of a proof."""
    return hmac.compare_digest(expected, received)
