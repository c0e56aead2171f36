"""Helpers the tests share (worlds, files, publishers, malformed messages); no tests here."""
