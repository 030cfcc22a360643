"""The one exception type palooza raises for bad input.

The command line turns it into a one-line message and a non-zero exit status.
"""


class PaloozaError(ValueError):
    """Bad input: the message is one line that says what is wrong and where."""
