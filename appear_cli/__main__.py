"""``python -m appear_cli``: the ``appear`` command line (:func:`appear_cli.cli.main`)."""

from appear_cli.cli import main

if __name__ == "__main__":  # pragma: no cover
    main()
