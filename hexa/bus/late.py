"""Replies that may still come after their transaction gave up on them, told apart by length.

Protocol 1.0 has no sequence numbers: a status packet says only which servo sent it and how many
parameters it carries. A reply that comes after its timeout (a stalled pty, a slow USB adapter)
must never be taken for the answer to a later request — above all not a later READ of the same
register, whose answer it would seem to be while carrying a position one tick old. So every
failed attempt notes a reply *pending* from that servo with that many parameters, until
:data:`LATE_REPLY_WINDOW` timeouts after the attempt; a later transaction to the servo expects
a reply of another length (a READ asks for more bytes than it needs:
:meth:`LateReplies.free_count`), or — where it cannot — waits the pending reply out. A pending
reply that arrives is recognised by its length, discarded and crossed off
(:meth:`LateReplies.arrived`). Only the retries of the transaction that left it may take it:
they ask the same question a moment later.
"""

from __future__ import annotations

LATE_REPLY_WINDOW = 2.0
"""A reply later than this many timeouts after its request is taken as lost for good."""


class LateReplies:
    """Pending late replies by servo and number of parameters: ``{servo: {params: [until,
    count]}}``. False when none is noted (the usual case: nothing to check)."""

    __slots__ = ("_by_servo",)

    def __init__(self) -> None:
        self._by_servo: dict[int, dict[int, list[float]]] = {}

    def __bool__(self) -> bool:
        return bool(self._by_servo)

    def __contains__(self, servo_id: object) -> bool:
        return servo_id in self._by_servo

    def note(self, servo_id: int, n_params: int, until: float) -> None:
        """One more reply of ``servo_id`` with ``n_params`` parameters may come until
        ``until`` (a failed attempt's)."""
        pending = self._by_servo.setdefault(servo_id, {}).get(n_params)
        if pending is None:
            self._by_servo[servo_id][n_params] = [until, 1.0]
        else:
            pending[0] = max(pending[0], until)
            pending[1] += 1

    def lengths(self, servo_id: int, now: float) -> frozenset[int]:
        """The parameter counts of ``servo_id``'s replies still pending at ``now`` (the
        expired ones forgotten)."""
        pending = self._by_servo.get(servo_id)
        if pending is None:
            return frozenset()
        for n_params in [n for n, (until, _) in pending.items() if until <= now]:
            del pending[n_params]
        if not pending:
            del self._by_servo[servo_id]
            return frozenset()
        return frozenset(pending)

    def pending(self, servo_id: int, n_params: int, now: float) -> float | None:
        """Until when a reply of ``servo_id`` with ``n_params`` parameters may still come,
        ``None`` if none is pending."""
        if n_params not in self.lengths(servo_id, now):
            return None
        return self._by_servo[servo_id][n_params][0]

    def arrived(self, servo_id: int, n_params: int) -> bool:
        """A status packet of ``servo_id`` with ``n_params`` parameters came that the
        transaction on the wire does not await: whether it was a pending late reply (then
        crossed off)."""
        pending = self._by_servo.get(servo_id)
        entry = None if pending is None else pending.get(n_params)
        if entry is None:
            return False
        entry[1] -= 1
        if entry[1] <= 0:
            del pending[n_params]  # type: ignore[union-attr]
            if not pending:
                del self._by_servo[servo_id]
        return True

    def forget(self, servo_id: int, n_params: int) -> None:
        """That reply was waited out (or can no longer come)."""
        pending = self._by_servo.get(servo_id)
        if pending is not None:
            pending.pop(n_params, None)
            if not pending:
                del self._by_servo[servo_id]

    def clear(self) -> None:
        self._by_servo.clear()

    def free_count(self, servo_id: int, address: int, count: int, table_size: int,
                   now: float) -> int | None:
        """The fewest bytes from ``address``, at least ``count`` and within ``table_size``,
        that a READ of ``servo_id`` can ask for without its reply's length matching a pending
        one's; ``None`` when there is no such count."""
        taken = self.lengths(servo_id, now)
        for n in range(count, table_size - address + 1):
            if n not in taken:
                return n
        return None
