"""Who may use the experimenter's side: its pages and the JSON API (both name conditions).

With a password set (``create_app(experimenter_password=...)``; ``sharedtable study serve``
takes it from the environment variable :data:`PASSWORD_ENV`), every experimenter page and API
call asks for HTTP Basic credentials, user :data:`USER`, and answers 401 without them; the
browser shows its own login prompt. Participant pages and the in-browser play stay open: a
participant's code and the pages' HMAC tokens guard them. Without a password nothing is asked
(the lab-network set-up documented in ``docs/study-server.md``).
"""

from __future__ import annotations

import secrets
from collections.abc import Callable

from fastapi import Depends, HTTPException, status
from fastapi.security import HTTPBasic, HTTPBasicCredentials

USER = "experimenter"
PASSWORD_ENV = "SHAREDTABLE_EXPERIMENTER_PASSWORD"

_BASIC = HTTPBasic(realm="sharedtable experimenter", auto_error=False)


def experimenter_guard(password: str) -> Callable[..., None]:
    """A FastAPI dependency that lets a request through only with the experimenter's
    credentials."""
    expected_user, expected_password = USER.encode(), password.encode()

    def require_experimenter(
        credentials: HTTPBasicCredentials | None = Depends(_BASIC),  # noqa: B008
    ) -> None:
        # Both compared in constant time, the user too, so a wrong name takes as long.
        ok = credentials is not None
        if ok:
            user_ok = secrets.compare_digest(credentials.username.encode(), expected_user)
            password_ok = secrets.compare_digest(credentials.password.encode(), expected_password)
            ok = user_ok and password_ok
        if not ok:
            raise HTTPException(
                status_code=status.HTTP_401_UNAUTHORIZED,
                detail=f"the experimenter's pages need user '{USER}' and its password",
                headers={"WWW-Authenticate": 'Basic realm="sharedtable experimenter"'},
            )

    return require_experimenter
