"""A live trial's last overhead camera frame in its progress row, for the experimenter's page.

Revision ID: 0006
Revises: 0005
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None


def upgrade() -> None:
    """Add ``trial_progress.frame_jpeg``, ``frame_t_s`` and ``frame_at`` (NULL: no frame).

    Added in place (``op.add_column``: ``ALTER TABLE ... ADD COLUMN``), as in ``0003``.
    """
    op.add_column("trial_progress", sa.Column("frame_jpeg", sa.LargeBinary, nullable=True))
    op.add_column("trial_progress", sa.Column("frame_t_s", sa.Float, nullable=True))
    op.add_column(
        "trial_progress", sa.Column("frame_at", sa.DateTime(timezone=True), nullable=True)
    )


def downgrade() -> None:
    """Remove them again (SQLite >= 3.35)."""
    for column in ("frame_at", "frame_t_s", "frame_jpeg"):
        op.drop_column("trial_progress", column)
