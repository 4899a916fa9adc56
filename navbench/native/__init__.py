"""Native kernels of navbench's hot loop, built at make setup or first use (build), with their JAX paths kept."""
