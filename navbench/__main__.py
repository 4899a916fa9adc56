from navbench.cli.main import app

app(prog_name="navbench")
