"""Native messages' gaps that mutation testing found (docs/testing.md)."""

from __future__ import annotations

from pcontrol.model.native import Captured, captured_stderr, native_messages, pinocchio_message


def test_a_capture_starts_empty_and_keeps_what_is_written():
    assert Captured().text == ""
    with captured_stderr() as out:
        pass
    assert out.text == ""
    assert native_messages("Error:   Joint [j] has no known type\n at line 5 in joint.cpp\n\n") == [
        "Joint [j] has no known type"
    ]


def test_pinocchio_messages_lose_the_cpp_location():
    exc = RuntimeError(
        "file: model.cpp\nfunction: f\nmessage:  the  joint\n is  unknown: message: x"
    )
    assert pinocchio_message(exc) == "the joint is unknown: message: x"
    assert pinocchio_message(ValueError(" plain   text ")) == "plain text"
