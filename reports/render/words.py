"""How the report's generated sentences join names and count things: ``"a, b and c"``,
``"two starts"``, ``"an 8,192-count encoder"``."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["article", "count_words", "join_words"]

_WORDS = ("no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def join_words(items: Sequence[str]) -> str:
    """The items as a list in a sentence.

    Parameters
    ----------
    items : sequence of str
        The names, in order.

    Returns
    -------
    str
        ``""``, ``"a"``, ``"a and b"``, ``"a, b and c"``.
    """
    items = list(items)
    if len(items) <= 2:
        return " and ".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def count_words(n: int, noun: str) -> str:
    """A count and its noun: spelt out up to ten, in digits beyond.

    Parameters
    ----------
    n : int
        The count (≥ 0).
    noun : str
        The singular noun (the plural adds ``s``).

    Returns
    -------
    str
        ``"one start"``, ``"two starts"``, ``"12 starts"``, ``"no starts"``.
    """
    return f"{_WORDS[n] if 0 <= n < len(_WORDS) else n} {noun}{'' if n == 1 else 's'}"


def article(number: str) -> str:
    """The indefinite article before a number written in digits.

    Parameters
    ----------
    number : str
        The number as printed, thousands separated by commas (``"4,096"``).

    Returns
    -------
    str
        ``"an"`` where the number is read with a vowel first (8…, 11, 18, 11,000, 18,000…),
        else ``"a"``.
    """
    lead = number.split(",")[0]
    return "an" if lead.startswith("8") or lead in ("11", "18") else "a"
