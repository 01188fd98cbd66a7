"""The exceptions of the rlc package."""


class InputError(ValueError):
    """Bad input, naming the field by its JSON pointer (RFC 6901), as the CLI and the API do.

    ``pointer`` is "" for the document itself, e.g. "/terrain/distribution/low"; ``detail``
    reads on from it ("must be < high (got 9 >= 8)").
    """

    def __init__(self, message, pointer="", detail=None):
        super().__init__(message)
        self.message = message
        self.pointer = pointer
        self.detail = message if detail is None else detail

    def __str__(self):
        return self.message


class ApiError(RuntimeError):
    """An error answer of the rlc service: an RFC 9457 problem document.

    ``status`` is the HTTP status, ``problem`` the document, ``pointer`` the JSON pointer of
    the first field it names ("" when none).
    """

    def __init__(self, status, problem):
        self.status = status
        self.problem = problem if isinstance(problem, dict) else {"detail": str(problem)}
        errors = self.problem.get("errors") or []
        self.pointer = errors[0].get("pointer", "") if errors else ""
        self.detail = self.problem.get("detail", "")
        super().__init__(f"HTTP {status}: {self.detail}")
