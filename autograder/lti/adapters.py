"""pylti1p3's extension points, filled in for the course (no framework here; the Starlette
request, cookies and redirects are in :mod:`autograder.server.lti`).

- :class:`StoreLaunchData`: pylti1p3's ``LaunchDataStorage`` on the store's ``lti_kv`` table,
  so the nonce and the launch data live on the server, not in a cookie the platform's
  cross-site POST may not bring;
- :class:`OnceNonceSession`: pylti1p3's ``SessionService`` with a nonce good once (the
  library only checks that it was issued; LTI 1.3 Core 5.1.3 / OIDC: "the nonce ... MUST be
  used only once");
- :class:`CachingServiceConnector`: the ``ServiceConnector`` with its access tokens kept in
  ``lti_kv`` until they expire.
"""

from __future__ import annotations

from typing import Any

from pylti1p3.launch_data_storage.base import LaunchDataStorage
from pylti1p3.service_connector import ServiceConnector
from pylti1p3.session import SessionService

from ..store import Store

#: What a login leaves for its launch, and a launch's data, live this long (s).
LAUNCH_LIFETIME = 3600


class StoreLaunchData(LaunchDataStorage):
    """Launch data in the course's store. Keys are not tied to a browser session cookie:
    each is (or contains) a fresh random state, nonce or launch id, and the browser is bound
    by the library's state cookie."""

    def __init__(self, store: Store) -> None:
        super().__init__()
        self.store = store

    def get_session_cookie_name(self) -> str | None:
        return None

    def can_set_keys_expiration(self) -> bool:
        return True

    def get_value(self, key: str) -> Any:
        return self.store.kv_get(self._prepare_key(key))

    def set_value(self, key: str, value: Any, exp: int | None = None) -> None:
        self.store.kv_set(self._prepare_key(key), value, exp or LAUNCH_LIFETIME)

    def check_value(self, key: str) -> bool:
        return self.store.kv_get(self._prepare_key(key)) is not None

    def take(self, key: str) -> bool:
        return self.store.kv_take(self._prepare_key(key))


class OnceNonceSession(SessionService):
    """The library's session service, on :class:`StoreLaunchData`, with a nonce taken out of
    the store when it is checked: a replayed ``id_token`` fails its nonce."""

    def __init__(self, request, store: Store) -> None:
        super().__init__(request)
        self.set_data_storage(StoreLaunchData(store))
        self.data_storage.set_request(request)

    def check_nonce(self, nonce: str) -> bool:
        return self.data_storage.take(self._get_key("nonce", nonce))

    def check_state_is_valid(self, state: str, id_token_hash: str) -> bool:
        # The library accepts a state it has seen with this id_token before, without its
        # cookie, to re-validate a launch; a launch here is validated once, so the state
        # cookie is always required.
        return False


class CachingServiceConnector(ServiceConnector):
    """Service tokens (client credentials, signed with the tool's key) reused until they
    expire (less a margin)."""

    store: Store | None = None

    def _get_cached_access_token(self, scope_key: str) -> str | None:
        return self.store.kv_get(f"token-{scope_key}") if self.store else None

    def _cache_access_token(self, scope_key: str, access_token: str, expires_in: float) -> None:
        lifetime = float(expires_in or 0) - 30
        if self.store and lifetime > 0:
            self.store.kv_set(f"token-{scope_key}", access_token, lifetime)


def connector_class(store: Store) -> type[CachingServiceConnector]:
    """The connector class a ``MessageLaunch`` makes its service connectors with."""
    return type("StoreServiceConnector", (CachingServiceConnector,), {"store": store})


def connector(registration, store: Store) -> CachingServiceConnector:
    c = CachingServiceConnector(registration)
    c.store = store
    return c
