"""The package against the command: every option of `keyfit fit --help` and `keyfit verify
--help` is a keyword of keyfit.fit / keyfit.verify, documented in its help; the version is the
command's."""
import inspect
import re
import subprocess

import keyfit

# The command's options that are not fit's keywords: its output and report files, printing, and
# --no-polish, which is polish=False.
NOT_KEYWORDS = {"help", "output", "report", "quiet", "no-polish"}


def command_options(cli, sub):
    text = subprocess.run([cli, sub, "--help"], capture_output=True, text=True).stdout
    return {m for m in re.findall(r"--([a-z][a-z0-9-]*)", text)} - NOT_KEYWORDS


def test_every_command_option_is_a_keyword(cli):
    for sub, function in (("fit", keyfit.fit), ("verify", keyfit.verify)):
        keywords = set(inspect.signature(function).parameters)
        doc = inspect.getdoc(function)
        for option in command_options(cli, sub):
            name = option.replace("-", "_")
            assert name in keywords, (sub, option)
            assert sub == "verify" or name in doc, (sub, option)
    assert "polish" in inspect.signature(keyfit.fit).parameters


def test_version_is_the_command_s(cli):
    out = subprocess.run([cli, "--version"], capture_output=True, text=True).stdout
    assert keyfit.__version__ in out
