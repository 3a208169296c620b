"""The course server (issue 16): ``python -m autograder --course DIR serve``; see
:mod:`autograder.server.app` and :mod:`autograder.server.run`."""
