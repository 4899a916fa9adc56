from navbench.cli import app

app(prog_name="navbench")
