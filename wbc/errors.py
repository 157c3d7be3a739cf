"""The root of the errors wbc raises: ``except WbcError`` catches every one of them."""


class WbcError(Exception):
    """An error wbc reports about its input, its installation or a numerical failure."""
