"""Captures every frame on one network interface, appended raw to a file until killed: the
security tests look in it for plaintext. Needs root (a packet socket); run it in the test's
own network namespace so that it sees that test's traffic only.

    capture.py IFACE OUT_FILE
"""
import socket
import sys

ETH_P_ALL = 0x0003


def main():
    iface, out = sys.argv[1], sys.argv[2]
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
    sock.bind((iface, 0))
    with open(out, "wb", buffering=0) as f:
        print("capturing", flush=True)
        while True:
            f.write(sock.recv(65535))


if __name__ == "__main__":
    main()
